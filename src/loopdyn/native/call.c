/* loopdyn's entry for one evaluation from Python: a CPython extension module (_ldcall).
 *
 * The same module serves every model: a Single holds the addresses of one model library's
 * entry points (runtime.c: ld_forward_dynamics_1, ld_inverse_dynamics_1), its parameters, one
 * partition (ind, dep) and a work buffer of its own, and calls them for one state with the
 * METH_FASTCALL convention, without the conversions of ctypes.  Every array handed in is checked
 * here (a float64 vector of the model's size, else ValueError naming it), so C never reads past a
 * buffer.  The GIL is held for the call: the work buffer is never used by two threads at once.
 * Built by loopdyn.native.library with the system compiler against the running Python and NumPy.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

typedef int (*fd_fn)(void *work, const double *p, double t, const double *q, const double *u, const double *tau,
                     const int *ind_u, const int *dep_u, double *qd, double *ud);
typedef int (*id_fn)(void *work, const double *p, double t, const double *q, const double *u, const double *ud,
                     const int *ind_u, const int *dep_u, double growth_limit, double cond_limit, double *tau,
                     double *cond);

typedef struct {
    PyObject_HEAD
    PyObject *owner, *params, *error;    /* the library (keeps its code loaded), p (float64), failed()'s callable */
    fd_fn fd;
    id_fn id;
    int n, k, p;                         /* coordinates, inputs, degrees of freedom */
    int *ind, *dep;                      /* the partition: p independent, n - p dependent speeds */
    double growth_limit, cond_limit;
    void *work_fd, *work_id;             /* each entry's work arrays, zeroed once (runtime.c: ld_work_size) */
} Single;

/* ``arg`` as a new reference to an aligned, C-contiguous float64 array of shape (size,), or NULL
 * with a ValueError naming ``name``; the common case (such an array) costs no conversion. */
static PyArrayObject *vector(PyObject *arg, const char *name, npy_intp size)
{
    if (PyArray_Check(arg)) {
        PyArrayObject *a = (PyArrayObject *)arg;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 1 && PyArray_DIM(a, 0) == size &&
            PyArray_ISCARRAY_RO(a) && PyArray_ISNOTSWAPPED(a)) {
            Py_INCREF(a);
            return a;
        }
        const char kind = PyArray_DESCR(a)->kind;
        if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f') {
            PyObject *dtype = PyObject_Str((PyObject *)PyArray_DESCR(a));
            PyErr_Format(PyExc_ValueError, "%s must hold real numbers, got dtype %S", name, dtype);
            Py_XDECREF(dtype);
            return NULL;
        }
    }
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(arg, NPY_DOUBLE, 0, 0, NPY_ARRAY_CARRAY_RO | NPY_ARRAY_NOTSWAPPED);
    if (!a) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be an array of %zd real numbers", name, (Py_ssize_t)size);
        return NULL;
    }
    if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != size) {
        PyObject *shape = PyObject_GetAttrString((PyObject *)a, "shape");
        PyErr_Format(PyExc_ValueError, "%s has shape %S, expected (%zd,)", name, shape, (Py_ssize_t)size);
        Py_XDECREF(shape);
        Py_DECREF(a);
        return NULL;
    }
    return a;
}

static int time_of(PyObject *arg, double *t)
{
    *t = PyFloat_AsDouble(arg);
    if (*t == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "t must be a real number [s], got %.80s", Py_TYPE(arg)->tp_name);
        return -1;
    }
    return 0;
}

static PyObject *empty(int size)
{
    npy_intp dims[1] = {size};
    return PyArray_SimpleNew(1, dims, NPY_DOUBLE);
}

#define DATA(a) ((double *)PyArray_DATA((PyArrayObject *)(a)))

/* The inputs, or NULL: the model has none (k = 0), and None or an empty array stand for them. */
static int inputs(Single *self, PyObject *arg, PyArrayObject **tau)
{
    *tau = NULL;
    if (self->k == 0 && (arg == Py_None || PyObject_Length(arg) == 0)) {
        PyErr_Clear();
        return 0;
    }
    *tau = vector(arg, "tau", self->k);
    return *tau ? 0 : -1;
}

static const double ZERO[1] = {0.0};

/* The exception of a failed evaluation, raised by the Python callable error(entry, code, t, q, cond). */
static void failed(Single *self, const char *entry, int code, double t, PyArrayObject *q, double cond)
{
    PyObject *r = PyObject_CallFunction(self->error, "sidOd", entry, code, t, (PyObject *)q, cond);
    Py_XDECREF(r);
    if (!PyErr_Occurred()) PyErr_Format(PyExc_RuntimeError, "%s failed with code %d", entry, code);
}

/* forward_dynamics(t, q, u, tau) -> (q̇, u̇): eq. (20) at one consistent state */
static PyObject *forward_dynamics(Single *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "forward_dynamics(t, q, u, tau) takes 4 arguments, got %zd", nargs);
        return NULL;
    }
    double t;
    if (time_of(args[0], &t)) return NULL;
    PyArrayObject *q = vector(args[1], "q", self->n), *u = q ? vector(args[2], "u", self->n) : NULL, *tau = NULL;
    PyObject *qd = NULL, *ud = NULL, *out = NULL;
    if (!u || inputs(self, args[3], &tau)) goto done;
    if (!(qd = empty(self->n)) || !(ud = empty(self->n))) goto done;
    const int code = self->fd(self->work_fd, DATA(self->params), t, DATA(q), DATA(u), tau ? DATA(tau) : ZERO, self->ind,
                              self->dep, DATA(qd), DATA(ud));
    if (code)
        failed(self, "forward_dynamics", code, t, q, 0.0);
    else
        out = PyTuple_Pack(2, qd, ud);
done:
    Py_XDECREF(q); Py_XDECREF(u); Py_XDECREF(tau); Py_XDECREF(qd); Py_XDECREF(ud);
    return out;
}

/* inverse_dynamics(t, q, u, ud) -> τ: eq. (19) at one sample */
static PyObject *inverse_dynamics(Single *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "inverse_dynamics(t, q, u, ud) takes 4 arguments, got %zd", nargs);
        return NULL;
    }
    if (!self->id) {
        PyErr_Format(PyExc_ValueError, "inverse dynamics in C needs as many inputs as degrees of freedom (%d != %d)",
                     self->k, self->p);
        return NULL;
    }
    double t, cond = 0.0;
    if (time_of(args[0], &t)) return NULL;
    PyArrayObject *q = vector(args[1], "q", self->n), *u = q ? vector(args[2], "u", self->n) : NULL;
    PyArrayObject *ud = u ? vector(args[3], "ud", self->n) : NULL;
    PyObject *tau = NULL;
    double none[1];                      /* where a model without inputs has its one (SZ(LD_K)) */
    if (!ud || !(tau = empty(self->k))) goto done;
    const int code = self->id(self->work_id, DATA(self->params), t, DATA(q), DATA(u), DATA(ud), self->ind, self->dep,
                              self->growth_limit, self->cond_limit, self->k ? DATA(tau) : none, &cond);
    if (code) {
        failed(self, "inverse_dynamics", code, t, q, cond);
        Py_CLEAR(tau);
    }
done:
    Py_XDECREF(q); Py_XDECREF(u); Py_XDECREF(ud);
    return tau;
}

static void single_dealloc(Single *self)
{
    Py_XDECREF(self->owner); Py_XDECREF(self->params); Py_XDECREF(self->error);
    PyMem_Free(self->ind); PyMem_Free(self->dep); PyMem_Free(self->work_fd); PyMem_Free(self->work_id);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* Single(owner, fd, id, params, n, k, ind, dep, growth_limit, cond_limit, fd_size, id_size, error): the
 * addresses fd and id (id 0: none), params a float64 array kept referenced, ind (p) and dep (n - p)
 * int sequences already checked by the caller, error the callable raising a failed evaluation's
 * exception (failed() above). */
static PyObject *single_new(PyTypeObject *type, PyObject *args, PyObject *kwargs)
{
    PyObject *owner, *params, *ind, *dep, *error;
    unsigned long long fd, id;
    int n, k;
    double growth_limit, cond_limit;
    Py_ssize_t fd_size, id_size;
    if (!PyArg_ParseTuple(args, "OKKO!iiOOddnnO", &owner, &fd, &id, &PyArray_Type, &params, &n, &k, &ind, &dep,
                          &growth_limit, &cond_limit, &fd_size, &id_size, &error))
        return NULL;
    if (!PyArray_ISCARRAY_RO((PyArrayObject *)params) || PyArray_TYPE((PyArrayObject *)params) != NPY_DOUBLE) {
        PyErr_SetString(PyExc_ValueError, "params must be a C-contiguous float64 array");
        return NULL;
    }
    Single *self = (Single *)type->tp_alloc(type, 0);
    if (!self) return NULL;
    Py_INCREF(owner); Py_INCREF(params); Py_INCREF(error);
    self->owner = owner; self->params = params; self->error = error;
    self->fd = (fd_fn)(uintptr_t)fd;
    self->id = (id_fn)(uintptr_t)id;
    self->n = n; self->k = k;
    self->growth_limit = growth_limit; self->cond_limit = cond_limit;
    const Py_ssize_t p = PySequence_Length(ind), m = PySequence_Length(dep);
    self->p = (int)p;
    self->ind = PyMem_Malloc(sizeof(int) * (p > 0 ? p : 1));
    self->dep = PyMem_Malloc(sizeof(int) * (m > 0 ? m : 1));
    self->work_fd = PyMem_Calloc(1, fd_size > 0 ? fd_size : 1);
    self->work_id = PyMem_Calloc(1, id_size > 0 ? id_size : 1);
    if (p < 0 || m < 0 || p + m != n || !self->ind || !self->dep || !self->work_fd || !self->work_id) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "ind and dep must partition the n speeds");
        Py_DECREF(self);
        return NULL;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *x = PySequence_GetItem(i < p ? ind : dep, i < p ? i : i - p);
        const long v = x ? PyLong_AsLong(x) : -1;
        Py_XDECREF(x);
        if (v < 0 || v >= n) {
            if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "ind and dep must be indices in 0..n-1");
            Py_DECREF(self);
            return NULL;
        }
        (i < p ? self->ind : self->dep)[i < p ? i : i - p] = (int)v;
    }
    return (PyObject *)self;
}

static PyMethodDef single_methods[] = {
    {"forward_dynamics", (PyCFunction)(void (*)(void))forward_dynamics, METH_FASTCALL,
     "forward_dynamics(t, q, u, tau) -> (qd, ud): eq. (20) at one consistent state (q, u (n,), tau (k,))"},
    {"inverse_dynamics", (PyCFunction)(void (*)(void))inverse_dynamics, METH_FASTCALL,
     "inverse_dynamics(t, q, u, ud) -> tau (k,): eq. (19) at one sample (q, u, ud (n,))"},
    {NULL, NULL, 0, NULL}};

static PyTypeObject SingleType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "_ldcall.Single",
    .tp_basicsize = sizeof(Single),
    .tp_dealloc = (destructor)single_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "One model's forward and inverse dynamics at one state, for one partition (loopdyn.native).",
    .tp_methods = single_methods,
    .tp_new = single_new,
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_ldcall", "loopdyn's one-evaluation entry", -1, NULL};

PyMODINIT_FUNC PyInit__ldcall(void)
{
    import_array();
    if (PyType_Ready(&SingleType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Py_INCREF(&SingleType);
    if (PyModule_AddObject(m, "Single", (PyObject *)&SingleType) < 0) {
        Py_DECREF(&SingleType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
