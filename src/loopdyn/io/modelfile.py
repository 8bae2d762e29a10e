"""Model files (YAML): ``load(path) -> Mechanism`` and ``save(mechanism, path)``.

The format is documented in ``model-format.md`` beside this package's modules.  A file is data: every expression
goes through :mod:`loopdyn.io.expressions` (a whitelist), and every error names the file,
the key path (``bodies[2].inertia``) and the line.
"""
from __future__ import annotations

import re
from collections.abc import Hashable
from contextlib import contextmanager
from pathlib import Path

import sympy as sp
import yaml

from ..errors import ModelError
from ..mechanism import LOAD_TYPES, Mechanism, _LOOP_COMPONENTS
from . import repeat
from .expressions import parse, to_text, transform_to_text

FORMAT = 1
_TOP = {"loopdyn", "name", "description", "parameters", "coordinates", "frames", "joints", "bodies", "loops",
        "constraints", "nonholonomic", "speeds", "loads", "actuators", "end_effector", "trajectories", "simulations",
        "repeat"}
_KEYS = {
    "parameter": ({"value"}, {"unit"}),
    "coordinate": ({"role"}, {"guess", "unit", "limits"}),
    "frame": ({"parent"}, {"transform"}),
    "body": ({"name", "frame", "mass"}, {"com", "inertia"}),
    "loop": ({"a", "b"}, {"name", "components", "joint", "axis", "axes"}),
    "joint": ({"type", "name"}, {"parent", "axis", "axes", "placement", "coordinates", "role", "guess", "limits"}),
    "repeat": ({"for"}, set(repeat.SECTIONS)),
    "constraint": ({"expr"}, {"name"}),
    "nonholonomic": ({"coefficients"}, {"name", "rhs"}),
    "speeds": (set(), {"X", "y", "V", "w"}),
    "actuator": ({"name"}, {"joint", "frame", "direction", "point", "torque", "reaction", "reaction_point", "unit",
                           "limit"}),
    "trajectory": ({"motion"}, {"duration"}),
    "simulation": ({"duration"}, {"initial", "speeds", "inputs"}),
}
_MERGE = "tag:yaml.org,2002:merge"
_DECIMAL = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
_MAX_NODES = 100_000   # the largest packaged file has about 600
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)   # libyaml when built: 5-10x faster, same nodes


class ModelFileError(ModelError):
    """A model file that does not parse or validate: names the file, the key path and the line."""

    def __init__(self, file, path: str, message: str, line: int | None = None):
        self.file, self.path, self.line = str(file), path, line
        where = f"{self.file}:{line}" if line else self.file
        super().__init__(f"{where}: {path + ': ' if path else ''}{message}")


class _Reader:
    """Walks the parsed data with the key path and line of every node at hand."""

    def __init__(self, file, text: str):
        self.file = file
        self.lines: dict[str, int] = {}
        self.extra: dict = {}          # section -> [(name, key path, spec)] made by repeat: blocks
        loader = None
        try:
            loader = _LOADER(text)
            node = loader.get_single_node()
            if node is not None:
                self._index(node, "", loader)
            self.data = loader.construct_document(node) if node is not None else None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            raise ModelFileError(file, "", f"YAML syntax error: {getattr(exc, 'problem', None) or exc}",
                                 mark.line + 1 if mark else None) from None
        except RecursionError:
            raise ModelFileError(file, "", "YAML nested too deeply") from None
        finally:
            if loader is not None:
                loader.dispose()

    def _index(self, node, path, loader):
        """Record the line of every key path; refuse a key given twice in one mapping (YAML would keep
        the last silently)."""
        self.lines[path] = node.start_mark.line + 1
        if len(self.lines) > _MAX_NODES:          # aliases can make a short file expand exponentially
            raise ModelFileError(self.file, "", f"more than {_MAX_NODES} values (YAML aliases expanded): "
                                 "not a model file")
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for k, v in node.value:
                line, name = k.start_mark.line + 1, k.value
                if isinstance(k, yaml.ScalarNode) and k.tag != _MERGE:
                    value = loader.construct_object(k)
                    name = value                   # as the data holds it: 'true' is True, '1.0' is 1.0
                key = f"{path}.{name}" if path else str(name)
                if isinstance(k, yaml.ScalarNode) and k.tag != _MERGE:
                    if isinstance(value, Hashable) and value in seen:
                        raise ModelFileError(self.file, key, f"duplicate key {k.value!r} (first given on line "
                                             f"{seen[value]})", line)
                    if isinstance(value, Hashable):
                        seen[value] = line
                self.lines[key] = line
                self._index(v, key, loader)
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                self._index(v, f"{path}[{i}]", loader)

    def error(self, path, message):
        path = str(path)
        line = self.lines.get(path)
        while line is None and path:
            path_up = path.rsplit(".", 1)[0] if "." in path else path.split("[")[0]
            if path_up == path:
                break
            path, line = path_up, self.lines.get(path_up)
        return ModelFileError(self.file, path, message, line)

    @contextmanager
    def at(self, path, keys=()):
        """Re-raise any ModelError from inside with this key path (refined to the first of ``keys``
        that the message names) and its line."""
        try:
            yield
        except ModelFileError:
            raise
        except ModelError as exc:
            msg = str(exc)
            key = next((k for k in keys if k in msg), None)
            raise self.error(f"{path}.{key}" if key else path, msg) from None

    def mapping(self, value, path, kind=None, keys=None):
        """``value`` as a mapping; with ``kind``, its keys checked against ``keys`` (required, optional),
        by default those of ``_KEYS[kind]``."""
        if not isinstance(value, dict):
            raise self.error(path, f"expected a mapping (key: value), got {type(value).__name__}")
        if kind is not None:
            required, optional = keys or _KEYS[kind]
            unknown = sorted(set(value) - required - optional, key=str)
            if unknown:
                raise self.error(f"{path}.{unknown[0]}", f"unknown key {unknown[0]!r} in {kind} "
                                 f"(expected {', '.join(sorted(required | optional))})")
            missing = sorted(required - set(value), key=str)
            if missing:
                raise self.error(path, f"{kind} needs key {missing[0]!r}")
        return value

    def entries(self, data, section, kind=None, named=False):
        """``(name, key path, spec)`` of each entry of a section: a mapping by name (``named``) or a
        list (name None); each spec is checked against ``kind``'s keys when given."""
        if named:
            items = [(str(k), f"{section}.{k}", v) for k, v in self.mapping(data.get(section, {}), section).items()]
        else:
            items = [(None, f"{section}[{i}]", v) for i, v in enumerate(self.sequence(data.get(section, []), section))]
        for name, path, spec in items + self.extra.get(section, []):
            yield name, path, (self.mapping(spec, path, kind) if kind else spec)

    def sequence(self, value, path):
        if not isinstance(value, list):
            raise self.error(path, f"expected a list, got {type(value).__name__}")
        return value

    def number(self, value, path):
        if isinstance(value, str) and _DECIMAL.fullmatch(value.strip()):
            value = float(value)           # YAML 1.1 reads 1e-3 (no dot) as text: take it as the number meant
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(path, f"expected a number, got {value!r}")
        try:
            return float(value)
        except OverflowError:
            raise self.error(path, f"number {value} is too large") from None

    def name(self, value, path, default=None):
        """A name (of a frame, body, load …) or a unit: text, or a number taken as text; None gives
        ``default``."""
        if value is None and default is not None:
            return default
        if isinstance(value, str):
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return str(value)
        raise self.error(path, f"expected a name, got {value!r}")


class _Fields:
    """One entry's values as a :class:`~loopdyn.mechanism.Load` reads them (``from_data(spec, read)``):
    names, expressions and 3-vectors, a missing optional key giving the default, every error located."""

    def __init__(self, reader, spec, path, required, symbols, with_speeds):
        self.r, self.spec, self.path, self.required = reader, spec, path, required
        self.symbols, self.with_speeds = symbols, with_speeds

    def _get(self, key, default):
        value = self.spec.get(key)
        if value is None and key in self.required:
            raise self.r.error(f"{self.path}.{key}", f"{key!r} needs a value")
        return default if value is None else value

    def name(self, key, default=None):
        value = self._get(key, None)
        return default if value is None else self.r.name(value, f"{self.path}.{key}")

    def expr(self, key, default=0):
        with self.r.at(f"{self.path}.{key}"):
            return parse(self._get(key, default), self.symbols)

    def vector(self, key, speeds=False):
        with self.r.at(f"{self.path}.{key}"):
            return _vector(self.r, self._get(key, [0, 0, 0]), f"{self.path}.{key}",
                           self.with_speeds if speeds else self.symbols)


def _vector(reader, value, path, symbols, size=3):
    reader.sequence(value, path)
    if len(value) != size:
        raise reader.error(path, f"expected {size} components, got {len(value)}")
    return [parse(v, symbols) for v in value]


def _inertia(reader, value, path, symbols):
    reader.sequence(value, path)
    if len(value) == 3 and not any(isinstance(v, list) for v in value):
        return sp.diag(*[parse(v, symbols) for v in value])
    if len(value) == 3 and all(isinstance(v, list) and len(v) == 3 for v in value):
        return sp.Matrix([[parse(v, symbols) for v in row] for row in value])
    raise reader.error(path, "expected three principal moments [Ixx, Iyy, Izz] or a 3x3 matrix")


def _matrix(reader, value, path, symbols):
    reader.sequence(value, path)
    rows = [reader.sequence(r, f"{path}[{i}]") if isinstance(r, list) else [r] for i, r in enumerate(value)]
    if not rows or any(len(row) != len(rows[0]) for row in rows):
        raise reader.error(path, "expected a vector or a matrix (rows of equal length)")
    return sp.Matrix([[parse(v, symbols) for v in row] for row in rows])


def loads(text: str, file="<string>") -> Mechanism:
    """A Mechanism from model-file text."""
    r = _Reader(file, text)
    data = r.mapping(r.data, "") if r.data is not None else r.mapping(None, "")
    unknown = sorted(set(data) - _TOP, key=str)
    if unknown:
        raise r.error(unknown[0], f"unknown key {unknown[0]!r} (expected {', '.join(sorted(_TOP))})")
    if data.get("loopdyn", FORMAT) != FORMAT:
        raise r.error("loopdyn", f"format version {data['loopdyn']!r} is not supported (expected {FORMAT})")
    r.extra = repeat.expand(r, data)
    m = Mechanism(r.name(data.get("name"), "name", Path(str(file)).stem),
                  description=r.name(data.get("description"), "description", ""))
    symbols = {}
    for name, path, spec in r.entries(data, "parameters", named=True):
        if not isinstance(spec, dict):
            spec = {"value": spec}
        r.mapping(spec, path, "parameter")
        with r.at(path):
            symbols[name] = m.parameter(str(name), r.number(spec["value"], f"{path}.value"),
                                        r.name(spec.get("unit"), f"{path}.unit", ""))
    for name, path, spec in r.entries(data, "coordinates", "coordinate", named=True):
        with r.at(path):
            symbols[name] = m.coordinate(str(name), spec["role"], r.number(spec.get("guess", 0.0), f"{path}.guess"),
                                         r.name(spec.get("unit"), f"{path}.unit", ""), _limits(r, spec, path))
    symbols["t"] = m.t
    speeds = {f"u_{c.name}": m.speed_symbol(c.name) for c in m.coordinates}
    _read_frames(r, data, m, symbols)
    _read_bodies(r, data, m, symbols)
    _read_constraints(r, data, m, symbols)
    _read_loads(r, data, m, symbols, {**symbols, **speeds})
    _read_actuators(r, data, m, symbols)
    if "end_effector" in data:
        with r.at("end_effector"):
            frame = r.name(data["end_effector"], "end_effector")
            m._need_frame(frame, "end_effector: frame")
            m.end_effector = frame
    _read_studies(r, data, m, symbols, {**symbols, **speeds})
    return m


def _joint_args(r, spec, path, symbols) -> dict:
    """The keyword arguments of ``Mechanism.joint_coordinates`` from a joint entry."""
    def axis(value, where):
        return r.name(value, where) if not isinstance(value, list) else _vector(r, value, where, symbols)

    out = {"kind": r.name(spec["type"], f"{path}.type"), "name": r.name(spec["name"], f"{path}.name")}
    if spec.get("axis") is not None:
        out["axis"] = axis(spec["axis"], f"{path}.axis")
    if spec.get("axes") is not None:
        out["axes"] = [axis(a, f"{path}.axes[{i}]") for i, a in enumerate(r.sequence(spec["axes"], f"{path}.axes"))]
    if spec.get("coordinates") is not None:
        out["coordinates"] = [r.name(c, f"{path}.coordinates") for c in r.sequence(spec["coordinates"],
                                                                                   f"{path}.coordinates")]
    for key, read in (("role", r.name), ("guess", r.number)):
        if spec.get(key) is not None:
            value = spec[key]
            out[key] = [read(v, f"{path}.{key}") for v in value] if isinstance(value, list) else read(value, f"{path}.{key}")
    if spec.get("limits") is not None:
        value = r.sequence(spec["limits"], f"{path}.limits")
        per = bool(value) and all(isinstance(v, list) or v is None for v in value)
        out["limits"] = [None if v is None else _limits(r, {"limits": v}, path) for v in value] if per else \
            _limits(r, spec, path)
    return out


def _read_frames(r, data, m, symbols):
    """Frames and joints, in the order their parents allow (a joint may sit on a frame and a frame on
    a joint); the joints' coordinates are declared first, so any transform may use them."""
    joints = []
    for _, path, spec in r.entries(data, "joints", "joint"):
        with r.at(path):
            args = _joint_args(r, spec, path, symbols)
            for sym in m.joint_coordinates(**args):
                symbols[str(sym)] = sym
        joints.append((path, spec, args))
    pending = [("frame", name, path, spec) for name, path, spec in r.entries(data, "frames", "frame", named=True)]
    pending += [("joint", None, path, (spec, args)) for path, spec, args in joints]
    def parent(item):
        kind, _, path, spec = item
        return r.name((spec[0] if kind == "joint" else spec).get("parent", "N"), f"{path}.parent")

    while pending:       # in file order, each as soon as its parent exists; none can: the first one's error
        ready = [item for item in pending if parent(item) == "N" or parent(item) in m.frames][:1] or pending[:1]
        kind, name, path, spec = item = ready[0]
        with r.at(path):
            if kind == "frame":
                m.frame(str(name), parent(item), parse(spec.get("transform", "trans(0, 0, 0)"), symbols,
                                                       transforms=True))
            else:
                spec, args = spec
                placement = parse(spec.get("placement", "trans(0, 0, 0)"), symbols, transforms=True)
                m.joint(args["kind"], args["name"], parent(item), args.get("axis"), placement,
                        axes=args.get("axes"), coordinates=args.get("coordinates"))
        pending.remove(item)


def _read_bodies(r, data, m, symbols):
    for _, path, spec in r.entries(data, "bodies", "body"):
        with r.at(path):
            com = _vector(r, spec.get("com", [0, 0, 0]), f"{path}.com", symbols)
            inertia = _inertia(r, spec["inertia"], f"{path}.inertia", symbols) if "inertia" in spec else None
            with r.at(path, keys=("inertia", "mass", "frame")):
                m.body(r.name(spec["name"], f"{path}.name"), r.name(spec["frame"], f"{path}.frame"),
                       parse(spec["mass"], symbols), com, inertia)


def _read_constraints(r, data, m, symbols):
    for _, path, spec in r.entries(data, "loops", "loop"):
        with r.at(path):
            joint = None if spec.get("joint") is None else r.name(spec["joint"], f"{path}.joint")
            axes = None if spec.get("axes") is None else [r.name(a, f"{path}.axes") for a in
                                                          r.sequence(spec["axes"], f"{path}.axes")]
            axis = None if spec.get("axis") is None else r.name(spec["axis"], f"{path}.axis")
            m.loop(r.name(spec["a"], f"{path}.a"), r.name(spec["b"], f"{path}.b"), spec.get("components"),
                   r.name(spec.get("name"), f"{path}.name", ""), joint, axis, axes)
    for _, path, spec in r.entries(data, "constraints", "constraint"):
        with r.at(path):
            m.constraint(parse(spec["expr"], symbols), r.name(spec.get("name"), f"{path}.name", ""))
    for _, path, spec in r.entries(data, "nonholonomic", "nonholonomic"):
        with r.at(path):
            coeffs = {str(k): parse(v, symbols) for k, v in r.mapping(spec["coefficients"], f"{path}.coefficients").items()}
            m.nonholonomic_constraint(coeffs, parse(spec.get("rhs", 0), symbols),
                                      r.name(spec.get("name"), f"{path}.name", ""))
    if "speeds" in data:
        spec = r.mapping(data["speeds"], "speeds", "speeds")
        with r.at("speeds"):
            m.set_speeds(**{k: _matrix(r, v, f"speeds.{k}", symbols) for k, v in spec.items()})


def _read_loads(r, data, m, symbols, with_speeds):
    for _, path, spec in r.entries(data, "loads"):
        kind = r.mapping(spec, path).get("type")
        if not isinstance(kind, str) or kind not in LOAD_TYPES:
            raise r.error(f"{path}.type", f"load type {kind!r} is not one of {', '.join(LOAD_TYPES)}")
        cls = LOAD_TYPES[kind]
        r.mapping(spec, path, kind, ({"type", *cls.REQUIRED}, set(cls.OPTIONAL)))
        with r.at(path):
            m.add_load(cls.from_data(spec, _Fields(r, spec, path, set(cls.REQUIRED), symbols, with_speeds)))


def _limits(r, spec, path):
    """A coordinate's ``limits: [lo, hi]`` as two numbers (the Mechanism checks lo < hi), or None."""
    if spec.get("limits") is None:
        return None
    value = r.sequence(spec["limits"], f"{path}.limits")
    if len(value) != 2:
        raise r.error(f"{path}.limits", f"expected [lo, hi], got {value!r}")
    return tuple(r.number(v, f"{path}.limits") for v in value)


def _read_actuators(r, data, m, symbols):
    for _, path, spec in r.entries(data, "actuators", "actuator"):
        opt = lambda key: _vector(r, spec[key], f"{path}.{key}", symbols) if key in spec else (0, 0, 0)  # noqa: E731
        text = lambda key: None if spec.get(key) is None else r.name(spec[key], f"{path}.{key}")  # noqa: E731
        limit = None if spec.get("limit") is None else r.number(spec["limit"], f"{path}.limit")
        with r.at(path):
            if "joint" in spec:
                m.actuator(text("name"), joint=parse(spec["joint"], symbols), unit=text("unit"), limit=limit)
            else:
                direction = _vector(r, spec["direction"], f"{path}.direction", symbols) if "direction" in spec else None
                torque = spec.get("torque", False)
                if not isinstance(torque, bool):
                    raise r.error(f"{path}.torque", f"expected true or false, got {torque!r}")
                m.actuator(text("name"), frame=text("frame"), direction=direction, point=opt("point"),
                           torque=torque, reaction=text("reaction"), reaction_point=opt("reaction_point"),
                           unit=text("unit"), limit=limit)


def _read_studies(r, data, m, symbols, with_speeds):
    def expressions(spec, key, path, table):
        out = {}
        for k, v in r.mapping(spec.get(key, {}), f"{path}.{key}").items():
            with r.at(f"{path}.{key}.{k}"):
                out[str(k)] = parse(v, table)
        return out

    for name, path, spec in r.entries(data, "trajectories", "trajectory", named=True):
        r.mapping(spec["motion"], f"{path}.motion")
        motion = expressions(spec, "motion", path, symbols)
        with r.at(path):
            m.trajectory(str(name), motion, r.number(spec.get("duration", 1.0), f"{path}.duration"))
    for name, path, spec in r.entries(data, "simulations", "simulation", named=True):
        values = {key: {str(k): r.number(v, f"{path}.{key}.{k}") for k, v in
                        r.mapping(spec.get(key, {}), f"{path}.{key}").items()} for key in ("initial", "speeds")}
        inputs = expressions(spec, "inputs", path, with_speeds)
        with r.at(path):
            m.simulation(str(name), r.number(spec["duration"], f"{path}.duration"), values["initial"],
                         values["speeds"], inputs)


def load(path) -> Mechanism:
    """Read a model file; :class:`ModelFileError` names the file, key path and line of any problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ModelFileError(path, "", "no such file") from None
    except UnicodeDecodeError as exc:
        raise ModelFileError(path, "", f"not a text file: byte {exc.object[exc.start]:#04x} at offset {exc.start} "
                             "is not UTF-8") from None
    except OSError as exc:
        raise ModelFileError(path, "", f"cannot read: {exc.strerror}") from None
    return loads(text, path)


# -- writing -------------------------------------------------------------------------------

def _vec_text(v):
    return [to_text(c) for c in v]


def _inertia_text(I):
    if all(I[i, j] == 0 for i in range(3) for j in range(3) if i != j):
        return [to_text(I[i, i]) for i in range(3)]
    return [[to_text(I[i, j]) for j in range(3)] for i in range(3)]


def _load_text(load):
    return {"type": load.KIND, **load.to_data(to_text)}


def _actuator_text(a):
    bound = {} if getattr(a, "limit", None) is None else {"limit": a.limit}
    if a.kind == "joint":
        return {"name": a.name, "joint": to_text(a.variable), "unit": a.unit, **bound}
    out = {"name": a.name, "frame": a.frame, "direction": _vec_text(a.direction), "point": _vec_text(a.point),
           "torque": a.kind == "torque", "unit": a.unit, **bound}
    if a.reaction:
        out.update(reaction=a.reaction, reaction_point=_vec_text(a.reaction_point))
    return out


def _components_text(components):
    for key, full in _LOOP_COMPONENTS.items():
        if tuple(components) == full:
            return key
    return list(components)


def _loop_text(lp):
    out = {"name": lp.name, "a": lp.frame_a, "b": lp.frame_b}
    if not getattr(lp, "joint", None):
        return {**out, "components": _components_text(lp.components)}
    axes = {} if not lp.axes else {"axis": lp.axes[0]} if len(lp.axes) == 1 else {"axes": list(lp.axes)}
    return {**out, "joint": lp.joint, **axes}


def to_data(m: Mechanism) -> dict:
    """The model-file data of a Mechanism (what :func:`save` writes)."""
    data = {"loopdyn": FORMAT, "name": m.name}
    if m.description:
        data["description"] = m.description
    data["parameters"] = {p.name: ({"value": p.value, "unit": p.unit} if p.unit else p.value) for p in m.parameters}
    data["coordinates"] = {c.name: {"role": c.role, "guess": c.guess, **({"unit": c.unit} if c.unit else {}),
                                    **({"limits": list(c.limits)} if getattr(c, "limits", None) else {})}
                           for c in m.coordinates}
    data["frames"] = {name: {"parent": f.parent, "transform": transform_to_text(f.transform)}
                      for name, f in m.frames.items()}
    data["bodies"] = [{"name": b.name, "frame": b.frame, "mass": to_text(b.mass), "com": _vec_text(b.com),
                       "inertia": _inertia_text(b.inertia)} for b in m.bodies]
    data["loops"] = [_loop_text(lp) for lp in m.loops]
    if m.constraints:
        data["constraints"] = [{"name": c.name, "expr": to_text(c.expr)} for c in m.constraints]
    if m.nonholonomic:
        data["nonholonomic"] = [{"name": c.name, "coefficients": {str(k): to_text(v) for k, v in c.coefficients.items()},
                                 "rhs": to_text(c.rhs)} for c in m.nonholonomic]
    sp_ = {k: [[to_text(x) for x in M.row(i)] for i in range(M.shape[0])] if M.shape[1] > 1 else _vec_text(M)
           for k, M in (("X", m.speeds.X), ("y", m.speeds.y), ("V", m.speeds.V), ("w", m.speeds.w)) if M is not None}
    if sp_:
        data["speeds"] = sp_
    data["loads"] = [_load_text(ld) for ld in m.loads]
    data["actuators"] = [_actuator_text(a) for a in m.actuators]
    if m.end_effector:
        data["end_effector"] = m.end_effector
    if m.trajectories:
        data["trajectories"] = {n: {"duration": tr.duration, "motion": {k: to_text(v) for k, v in tr.motion.items()}}
                                for n, tr in m.trajectories.items()}
    if m.simulations:
        data["simulations"] = {n: {"duration": s.duration, "initial": dict(s.initial), "speeds": dict(s.speeds),
                                   "inputs": {k: to_text(v) for k, v in s.inputs.items()}}
                               for n, s in m.simulations.items()}
    return data


class _Dumper(yaml.SafeDumper):
    pass


def _represent_list(dumper, value):
    flow = all(not isinstance(v, (list, dict)) for v in value) or all(isinstance(v, list) for v in value)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", value, flow_style=flow and len(str(value)) < 100)


def _represent_dict(dumper, value):
    flow = all(not isinstance(v, (list, dict)) for v in value.values()) and len(str(value)) < 90
    return dumper.represent_mapping("tag:yaml.org,2002:map", value.items(), flow_style=flow)


_Dumper.add_representer(list, _represent_list)
_Dumper.add_representer(dict, _represent_dict)


def dumps(m: Mechanism) -> str:
    return yaml.dump(to_data(m), Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=110)


def save(m: Mechanism, path) -> Path:
    """Write ``m`` as a model file; ``load(save(m))`` derives the same equations."""
    path = Path(path)
    path.write_text(f"# loopdyn model file (format {FORMAT}); see docs/model-format.md\n" + dumps(m))
    return path


__all__ = ["ModelFileError", "dumps", "load", "loads", "save", "to_data"]
