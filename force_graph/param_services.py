"""ROS 2 parameter services on every node, driven by its ``ParameterSchema`` declarations.

From a node's first spin on it serves, exactly as rclpy does (``rcl_interfaces/srv/*``):

| service | type |
|---|---|
| ``~/list_parameters`` | ListParameters |
| ``~/get_parameters`` | GetParameters |
| ``~/set_parameters`` | SetParameters (each parameter on its own) |
| ``~/set_parameters_atomically`` | SetParametersAtomically (all or none) |
| ``~/describe_parameters`` | DescribeParameters |
| ``~/get_parameter_types`` | GetParameterTypes |

and publishes every accepted change on ``/parameter_events`` (rcl_interfaces/msg/ParameterEvent).
A declaration with ``dynamic=True`` may change at run time (after its type/range/choices
check and the node's ``add_on_set_parameters_callback`` callbacks); any other is read-only
and refused with a reason, as are undeclared names, wrong types and out-of-range values.
``use_sim_time`` is fixed at start (``-p use_sim_time:=true``); rclpy would switch the
clock at run time, which this runtime's timers do not support.

Descriptors carry the unit (in ``description`` and ``additional_constraints``), the range
(``floating_point_range`` / ``integer_range`` for scalars), choices and list length (in
``additional_constraints``) and ``read_only = not dynamic``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from . import msgs, qos as qos_mod
from .params import ParameterDecl, ParameterError
from .services import Service

# rcl_interfaces/msg/ParameterType
NOT_SET, BOOL, INTEGER, DOUBLE, STRING, BYTE_ARRAY, BOOL_ARRAY, INTEGER_ARRAY, DOUBLE_ARRAY, STRING_ARRAY = range(10)
TYPE_NAMES = {NOT_SET: "not set", BOOL: "boolean", INTEGER: "integer", DOUBLE: "double", STRING: "string",
              BYTE_ARRAY: "byte array", BOOL_ARRAY: "boolean array", INTEGER_ARRAY: "integer array",
              DOUBLE_ARRAY: "double array", STRING_ARRAY: "string array"}
_FIELD = {BOOL: "bool_value", INTEGER: "integer_value", DOUBLE: "double_value", STRING: "string_value",
          BYTE_ARRAY: "byte_array_value", BOOL_ARRAY: "bool_array_value", INTEGER_ARRAY: "integer_array_value",
          DOUBLE_ARRAY: "double_array_value", STRING_ARRAY: "string_array_value"}

#: rmw_qos_profile_parameter_events: reliable, volatile, keep last 1000.
PARAMETER_EVENTS = qos_mod.QosProfile(depth=1000)

SERVICES = {
    "list_parameters": "rcl_interfaces/srv/ListParameters",
    "get_parameters": "rcl_interfaces/srv/GetParameters",
    "set_parameters": "rcl_interfaces/srv/SetParameters",
    "set_parameters_atomically": "rcl_interfaces/srv/SetParametersAtomically",
    "describe_parameters": "rcl_interfaces/srv/DescribeParameters",
    "get_parameter_types": "rcl_interfaces/srv/GetParameterTypes",
}


@dataclass
class Parameter:
    """One parameter as a set-parameters callback sees it."""

    name: str
    value: Any


# ----- values ---------------------------------------------------------------------------------------

def type_of_value(value) -> int:
    """ParameterType of a Python value (lists by their elements; an empty list is a double array)."""
    if value is None:
        return NOT_SET
    if isinstance(value, bool):
        return BOOL
    if isinstance(value, int):
        return INTEGER
    if isinstance(value, float):
        return DOUBLE
    if isinstance(value, str):
        return STRING
    if isinstance(value, (bytes, bytearray)):
        return BYTE_ARRAY
    if isinstance(value, (list, tuple)):
        items = list(value)
        if items and all(isinstance(v, bool) for v in items):
            return BOOL_ARRAY
        if items and all(isinstance(v, int) and not isinstance(v, bool) for v in items):
            return INTEGER_ARRAY
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
            return DOUBLE_ARRAY
        if all(isinstance(v, str) for v in items):
            return STRING_ARRAY
    raise ParameterError(f"no ROS parameter type holds {type(value).__name__} {value!r}")


def type_of_decl(decl: ParameterDecl) -> int:
    if decl.type is list and decl.items is not None:
        return {bool: BOOL_ARRAY, int: INTEGER_ARRAY, float: DOUBLE_ARRAY, str: STRING_ARRAY}[decl.items]
    if decl.type is list:
        t = type_of_value(decl.default)
        return DOUBLE_ARRAY if t == INTEGER_ARRAY and any(isinstance(v, float) for v in decl.default) else t
    return {bool: BOOL, int: INTEGER, float: DOUBLE, str: STRING}[decl.type]


def to_msg(value, ptype: int | None = None):
    """rcl_interfaces/msg/ParameterValue of a Python value."""
    pv = msgs.get("rcl_interfaces/msg/ParameterValue")()
    ptype = type_of_value(value) if ptype is None else ptype
    pv.type = ptype
    if ptype == DOUBLE_ARRAY:
        value = [float(v) for v in value]
    elif ptype == DOUBLE:
        value = float(value)
    if ptype != NOT_SET:
        setattr(pv, _FIELD[ptype], list(value) if isinstance(value, (list, tuple, bytes, bytearray)) else value)
    return pv


def from_msg(pv) -> Any:
    """Python value of an rcl_interfaces/msg/ParameterValue (None if not set)."""
    if pv.type == NOT_SET:
        return None
    if pv.type not in _FIELD:
        raise ParameterError(f"unknown parameter type {pv.type}")
    value = getattr(pv, _FIELD[pv.type])
    if pv.type == BOOL:
        return bool(value)
    if pv.type == BOOL_ARRAY:
        return [bool(v) for v in value]
    if pv.type == BYTE_ARRAY:
        return bytes(value)
    return list(value) if isinstance(value, list) else value


def _coerce(decl: ParameterDecl, value):
    """Widen ints to the declared float (scalar or list elements) before the declaration's check."""
    if decl.type is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if decl.type is list and isinstance(value, (list, tuple)) and type_of_decl(decl) == DOUBLE_ARRAY:
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return [float(v) for v in value]
    return value


def descriptor(decl: ParameterDecl):
    """rcl_interfaces/msg/ParameterDescriptor of a declaration."""
    d = msgs.get("rcl_interfaces/msg/ParameterDescriptor")()
    d.name = decl.name
    d.type = type_of_decl(decl)
    d.description = decl.description + (f" [{decl.unit}]" if decl.unit else "")
    d.read_only = not decl.dynamic
    d.dynamic_typing = False
    extra = []
    if decl.unit:
        extra.append(f"unit: {decl.unit}")
    if decl.range is not None:
        lo, hi = decl.range
        if decl.type is float:
            d.floating_point_range = [msgs.get("rcl_interfaces/msg/FloatingPointRange")(
                from_value=float(lo), to_value=float(hi), step=0.0)]
        elif decl.type is int and all(math.isfinite(v) for v in (lo, hi)):
            d.integer_range = [msgs.get("rcl_interfaces/msg/IntegerRange")(
                from_value=int(lo), to_value=int(hi), step=0)]
        else:
            extra.append(f"elements in [{lo}, {hi}]")
    if decl.choices is not None:
        extra.append("one of: " + ", ".join(map(str, decl.choices)))
    if decl.length is not None:
        extra.append(f"length: {decl.length}")
    d.additional_constraints = "; ".join(extra)
    return d


# ----- setting ----------------------------------------------------------------------------------------

def _check_one(node, name: str, value) -> tuple[Any, str | None]:
    """(checked value, None) or (None, reason) -- before the node's callbacks."""
    decl = node.parameters.decls.get(name)
    if decl is None:
        return None, f"parameter '{name}' is not declared"
    if value is None:
        return None, f"parameter '{name}' cannot be undeclared (statically declared)"
    if name == "use_sim_time":
        if value == node.parameters.values.get(name):
            return value, None
        return None, "use_sim_time is fixed at start (-p use_sim_time:=true): this runtime cannot switch clocks"
    if not decl.dynamic:
        return None, f"Trying to set a read-only parameter: {name} (set it at start: -p {name}:=...)"
    value = _coerce(decl, value)
    try:
        got = type_of_value(value) if not isinstance(value, (list, tuple)) or value else None
    except ParameterError as exc:
        return None, str(exc)
    want = type_of_decl(decl)
    if got is not None and got != want and not (want == DOUBLE_ARRAY and got in (DOUBLE_ARRAY, INTEGER_ARRAY)):
        return None, (f"Wrong parameter type, parameter {name} is of type {TYPE_NAMES[want]}, "
                      f"setting it to {TYPE_NAMES[got]} is not allowed.")
    try:
        return decl.check(value), None
    except ParameterError as exc:
        return None, str(exc)


def _run_callbacks(node, params: list[Parameter]) -> str | None:
    for cb in list(node._on_set_parameters):
        try:
            res = cb(params)
        except Exception as exc:  # a failing callback refuses, never takes the node down
            node.diagnostics.count("parameter_callback_errors")
            return f"set-parameters callback raised {type(exc).__name__}: {exc}"
        if res is None or res is True:
            continue
        if res is False:
            return "refused by the node"
        if isinstance(res, str):
            return res
        if isinstance(res, tuple):
            ok, reason = res
            if not ok:
                return reason or "refused by the node"
            continue
        if hasattr(res, "successful"):
            if not res.successful:
                return res.reason or "refused by the node"
            continue
    return None


def _apply(node, params: list[Parameter]) -> None:
    old = {p.name: node.parameters.values.get(p.name) for p in params}
    for p in params:
        node.parameters.values[p.name] = p.value
    changed = [p for p in params if old[p.name] != p.value]
    if changed:
        for p in changed:
            node.get_logger().info(f"parameter {p.name}: {old[p.name]!r} -> {p.value!r}")
        svc = node.parameter_services
        if svc is not None:
            svc.publish_event(changed)


def set_parameters(node, params: list, atomic: bool = False) -> list[tuple[bool, str]]:
    """Validate, run the node's callbacks, store and announce ``[(name, value), ...]``."""
    items = [p if isinstance(p, Parameter) else Parameter(*p) for p in params]
    if atomic:
        checked, reasons = [], []
        for p in items:
            value, reason = _check_one(node, p.name, p.value)
            checked.append(Parameter(p.name, value))
            reasons.append(reason)
        bad = [r for r in reasons if r]
        if bad:
            return [(False, "; ".join(bad))]
        reason = _run_callbacks(node, checked)
        if reason:
            return [(False, reason)]
        _apply(node, checked)
        return [(True, "")]
    out = []
    for p in items:
        value, reason = _check_one(node, p.name, p.value)
        if reason is None:
            reason = _run_callbacks(node, [Parameter(p.name, value)])
        if reason:
            out.append((False, reason))
            continue
        _apply(node, [Parameter(p.name, value)])
        out.append((True, ""))
    return out


def list_names(names: list[str], prefixes: list[str], depth: int) -> tuple[list[str], list[str]]:
    """rclpy's list_parameters selection: names under the prefixes, at most ``depth`` levels (0 = all)."""
    out, pre = [], set()
    for name in sorted(names):
        if prefixes:
            hit = False
            for prefix in prefixes:
                if name == prefix or name.startswith(prefix + "."):
                    rest = name[len(prefix) + 1:]
                    if depth == 0 or rest.count(".") < depth:
                        hit = True
            if not hit:
                continue
        elif depth and name.count(".") >= depth:
            continue
        out.append(name)
        if "." in name:
            pre.add(name.rsplit(".", 1)[0])
    return out, sorted(pre)


class ParameterServices:
    """The six parameter services and the /parameter_events publisher of one node."""

    def __init__(self, node):
        self.node = node
        self.events = node.create_publisher("rcl_interfaces/msg/ParameterEvent", "/parameter_events",
                                            PARAMETER_EVENTS, announce=False)
        self.services = {}
        for short, srv_type in SERVICES.items():
            srv = Service(node, srv_type, f"~/{short}", getattr(self, "_" + short))
            node.services.append(srv)  # announced with the node's first ros_discovery_info sample
            self.services[short] = srv

    def publish_event(self, changed: list[Parameter]) -> None:
        ev = msgs.get("rcl_interfaces/msg/ParameterEvent")()
        ns = self.node.now_ns()
        ev.stamp.sec, ev.stamp.nanosec = divmod(ns, 1_000_000_000)
        ev.node = self.node.fully_qualified_name
        ev.changed_parameters = [self._param_msg(p.name, p.value) for p in changed]
        self.events.publish(ev)

    def _param_msg(self, name, value):
        decl = self.node.parameters.decls.get(name)
        ptype = type_of_decl(decl) if decl is not None else None
        return msgs.get("rcl_interfaces/msg/Parameter")(name=name, value=to_msg(value, ptype))

    def _value(self, name):
        decl = self.node.parameters.decls.get(name)
        if decl is None:
            return to_msg(None)
        return to_msg(self.node.parameters.values[name], type_of_decl(decl))

    # ----- service callbacks (the node's executor) -----------------------------------------
    def _list_parameters(self, req, resp):
        names, prefixes = list_names(list(self.node.parameters.decls), list(req.prefixes), int(req.depth))
        resp.result.names, resp.result.prefixes = names, prefixes
        return resp

    def _get_parameters(self, req, resp):
        resp.values = [self._value(n) for n in req.names]
        return resp

    def _get_parameter_types(self, req, resp):
        decls = self.node.parameters.decls
        resp.types = [type_of_decl(decls[n]) if n in decls else NOT_SET for n in req.names]
        return resp

    def _describe_parameters(self, req, resp):
        decls = self.node.parameters.decls
        out = []
        for n in req.names:
            if n in decls:
                out.append(descriptor(decls[n]))
            else:  # rclpy raises ParameterNotDeclaredException; a ROS client sees an empty descriptor list
                out = []
                break
        resp.descriptors = out
        return resp

    def _decode(self, parameters) -> list[Parameter] | str:
        out = []
        for p in parameters:
            try:
                out.append(Parameter(p.name, from_msg(p.value)))
            except ParameterError as exc:
                return str(exc)
        return out

    def _set_parameters(self, req, resp):
        result_cls = msgs.get("rcl_interfaces/msg/SetParametersResult")
        results = []
        for p in req.parameters:
            try:
                value = from_msg(p.value)
            except ParameterError as exc:
                results.append(result_cls(successful=False, reason=str(exc)))
                continue
            (ok, reason), = set_parameters(self.node, [Parameter(p.name, value)])
            results.append(result_cls(successful=ok, reason=reason))
        resp.results = results
        return resp

    def _set_parameters_atomically(self, req, resp):
        decoded = self._decode(req.parameters)
        if isinstance(decoded, str):
            resp.result.successful, resp.result.reason = False, decoded
            return resp
        (ok, reason), = set_parameters(self.node, decoded, atomic=True)
        resp.result.successful, resp.result.reason = ok, reason
        return resp


# ----- client side (fgraph param, tests) ------------------------------------------------------------

class ParameterClient:
    """Calls a remote node's parameter services through ``node``'s clients."""

    def __init__(self, node, target: str, timeout: float = 5.0):
        self.node = node
        self.target = target if target.startswith("/") else "/" + target
        self.timeout = timeout
        self._clients: dict[str, Any] = {}

    def _call(self, short: str, **fields):
        cli = self._clients.get(short)
        if cli is None:
            cli = self.node.create_client(SERVICES[short], f"{self.target}/{short}")
            self._clients[short] = cli
        return cli.call(cli.request_type(**fields), timeout=self.timeout)

    def list(self, prefixes=(), depth: int = 0) -> list[str]:
        return list(self._call("list_parameters", prefixes=list(prefixes), depth=depth).result.names)

    def get(self, names: list[str]) -> list[Any]:
        values = self._call("get_parameters", names=list(names)).values
        return [from_msg(v) for v in values]

    def get_msgs(self, names: list[str]) -> list:
        return list(self._call("get_parameters", names=list(names)).values)

    def types(self, names: list[str]) -> list[int]:
        return list(self._call("get_parameter_types", names=list(names)).types)

    def describe(self, names: list[str]) -> list:
        return list(self._call("describe_parameters", names=list(names)).descriptors)

    def _params(self, values: dict) -> list:
        pcls = msgs.get("rcl_interfaces/msg/Parameter")
        return [pcls(name=k, value=to_msg(v)) for k, v in values.items()]

    def set(self, values: dict) -> list[tuple[bool, str]]:
        res = self._call("set_parameters", parameters=self._params(values)).results
        return [(bool(r.successful), r.reason) for r in res]

    def set_atomically(self, values: dict) -> tuple[bool, str]:
        r = self._call("set_parameters_atomically", parameters=self._params(values)).result
        return bool(r.successful), r.reason


# ----- bumpless gain changes ------------------------------------------------------------------------

class Blend:
    """A parameter that moves to a new value along a linear ramp instead of jumping.

        kp = Blend(100.0, duration=0.2)           # [s] ramp time

        def on_set(params):                        # node.add_on_set_parameters_callback(on_set)
            for p in params:
                if p.name == "kp":
                    kp.set(p.value, node.now())

        tau = kp.value(node.now()) * error         # in the control law

    A gain changed while the arm is in contact then changes the commanded torque by at most
    ``|new - old| * |error| * dt / duration`` per control period (no step).  A new target during
    a ramp starts from the value reached.  Scalars or numpy arrays; time in s.
    """

    def __init__(self, value, duration: float):
        if not duration >= 0.0:
            raise ValueError(f"blend duration must be >= 0 s, got {duration}")
        self.duration = float(duration)
        self._from = self._to = value
        self._t0 = -math.inf

    def set(self, target, now: float) -> None:
        self._from = self.value(now)
        self._to = target
        self._t0 = float(now)

    @property
    def target(self):
        return self._to

    def value(self, now: float):
        if self.duration == 0.0 or now >= self._t0 + self.duration:
            return self._to
        s = max(0.0, (now - self._t0) / self.duration)
        return self._from + (self._to - self._from) * s
