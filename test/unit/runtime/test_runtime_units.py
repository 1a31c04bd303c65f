"""Unit tests of the runtime pieces that need no second process: names, args, params, QoS, timers."""

import math
import threading

import pytest

from force_graph import names, params, qos, ros_args
from force_graph.clock import SimClock, Timer


def test_name_resolution_and_dds_mapping():
    assert names.resolve("joint_states", "/") == "/joint_states"
    assert names.resolve("cmd", "/arm") == "/arm/cmd"
    assert names.resolve("/abs", "/arm") == "/abs"
    assert names.resolve("~/tare", "/ft", "driver") == "/ft/driver/tare"
    assert names.to_dds_topic("/a/b") == "rt/a/b"
    assert names.from_dds_topic("rt/a/b") == "/a/b"
    assert names.from_dds_topic("ros_discovery_info") is None
    for bad in ("", "/a//b", "/1abc", "/a b"):
        with pytest.raises(names.NameError_):
            names.resolve(bad)


def test_ros_args_parsing(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("talker:\n  ros__parameters:\n    rate: 5.0\n    nested: {gain: 2}\n"
                 "/**:\n  ros__parameters:\n    use_sim_time: true\n")
    a = ros_args.parse(["user1", "--ros-args", "-r", "/x:=/y", "-r", "talker:/p:=/q", "-r", "__node:=t2",
                        "-p", "rate:=20", "-p", "name:=hello", "-p", "list:=[1.0, 2.0]", "--params-file", str(f),
                        "--log-level", "debug", "--", "user2"])
    assert a.user_args == ["user1", "user2"]
    assert a.params == {"rate": 20, "name": "hello", "list": [1.0, 2.0]}
    assert a.topic_remaps("talker") == [("/x", "/y"), ("/p", "/q")]
    assert a.topic_remaps("other") == [("/x", "/y")]
    assert a.node_name_override("talker") == "t2"
    assert a.log_level == "DEBUG"
    loaded = ros_args.load_params_file(f, "talker")
    assert loaded == {"use_sim_time": True, "rate": 5.0, "nested.gain": 2}


@pytest.mark.parametrize("argv,match", [
    (["--ros-args", "-p"], "needs a value"),
    (["--ros-args", "-p", "novalue"], "name:=value"),
    (["--ros-args", "--bogus"], "unknown ROS argument"),
    (["--ros-args", "--params-file", "/no/such.yaml"], "no such file"),
])
def test_ros_args_errors(argv, match):
    with pytest.raises(ros_args.RosArgsError, match=match):
        ros_args.parse(argv)


@pytest.mark.parametrize("text,match", [
    ("talker: [unclosed", "not valid YAML"),
    ("- a\n- b\n", "top level"),
    ("talker:\n  rate: 5\n", "ros__parameters"),
])
def test_params_file_errors(tmp_path, text, match):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ros_args.RosArgsError, match=match):
        ros_args.load_params_file(f, "talker")


@pytest.mark.parametrize("text,value", [
    # issue 10 item 7: YAML 1.1 read these as strings; rcl reads numbers with strtol/strtod
    ("1e308", 1e308), ("1e6", 1e6), ("1e20", 1e20), ("-2.5E-3", -2.5e-3), (".5", 0.5), ("5.", 5.0),
    ("0x1F", 31), ("017", 15), ("08", 8.0), ("9223372036854775808", 9.223372036854775808e18),
    (".inf", math.inf), ("-.Inf", -math.inf), ("inf", math.inf),
    ("yes", True), ("On", True), ("n", False), ("OFF", False), ("true", True),
    ("'1e6'", "1e6"), ('"yes"', "yes"), ("1_000", "1_000"), ("1e400", "1e400"), ("base_link", "base_link"),
    ("[1e3, 2]", [1000.0, 2]), ("", ""),
])
def test_parameter_values_are_typed_as_rcl_types_them(text, value):
    assert ros_args.parse_value(text) == value
    assert type(ros_args.parse_value(text)) is type(value)


def test_nan_parameter_and_params_file_numbers(tmp_path):
    assert math.isnan(ros_args.parse_value("nan")) and math.isnan(ros_args.parse_value(".NaN"))
    a = ros_args.parse(["--ros-args", "-p", "rate:=1e6", "-p", "seed:=1e20", "-p", "limit:=1e308"])
    assert a.params == {"rate": 1e6, "seed": 1e20, "limit": 1e308}
    f = tmp_path / "p.yaml"
    f.write_text("talker:\n  ros__parameters:\n    rate: 1e6\n    y: 2e-3\n    on: yes\n")
    # keys stay names: 'y' and 'on' are parameters, not booleans
    assert ros_args.load_params_file(f, "talker") == {"rate": 1e6, "y": 2e-3, "on": True}


@pytest.mark.parametrize("content", [
    "talker: [unclosed\n  x: 1\n",
    "talker:\n  ros__parameters:\n    rate: 5\n   bad indent: 1\n",
    "\tname: tab\n",
])
def test_params_file_that_is_not_yaml_is_one_line(tmp_path, content):
    """Issue 10 item 7: a params file that is not YAML gave a 5-line message."""
    f = tmp_path / "bad.yaml"
    f.write_text(content)
    with pytest.raises(ros_args.RosArgsError) as err:
        ros_args.load_params_file(f, "talker")
    text = str(err.value)
    assert "\n" not in text and "not valid YAML" in text and "line " in text, text


def test_params_file_that_is_binary_is_one_line(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_bytes(bytes(range(256)))
    with pytest.raises(ros_args.RosArgsError) as err:
        ros_args.load_params_file(f, "talker")
    assert "\n" not in str(err.value)


def test_parameter_declaration_checks():
    p = params.Parameters(overrides={"rate": 500, "gain": "high", "limits": [1.0, 2.0]})
    assert p.declare("rate", 1000.0, unit="Hz", range=(1.0, 5000.0)) == 500.0  # int widened to float
    with pytest.raises(params.ParameterError, match="'gain': expected float"):
        p.declare("gain", 1.0)
    with pytest.raises(params.ParameterError, match="'limits': expected 3 elements"):
        p.declare("limits", [0.0, 0.0, 0.0], length=3)
    with pytest.raises(params.ParameterError, match="'mode'.*not one of"):
        params.Parameters(overrides={"mode": "fast"}).declare("mode", "realtime", choices=("realtime", "lockstep"))
    with pytest.raises(params.ParameterError, match="outside"):
        params.Parameters(overrides={"k": 9.0}).declare("k", 1.0, range=(0.0, 5.0), unit="N/m")
    with pytest.raises(params.ParameterError, match="not finite"):
        params.Parameters(overrides={"k": math.nan}).declare("k", 1.0)
    q = params.Parameters(overrides={"typo": 1})
    q.declare("rate", 1.0)
    assert q.undeclared_overrides() == ["typo"]
    assert "| `rate` | float |" in q.table()


def test_qos_profiles_map_to_rmw_semantics():
    from cyclonedds.core import Policy
    dq = qos.SENSOR_DATA.to_dds("RIHS01_abc")
    assert Policy.Reliability.BestEffort in dq
    assert Policy.History.KeepLast(5) in dq
    assert Policy.DataRepresentation(use_cdrv0_representation=True) in dq
    assert Policy.Userdata(b"typehash=RIHS01_abc;") in dq
    rq = qos.DEFAULT.to_dds()
    assert Policy.History.KeepLast(10) in rq and Policy.Durability.Volatile in rq
    wd = qos.watchdog(qos.SENSOR_DATA, 0.002, 3)
    assert Policy.Deadline(6_000_000) in wd.to_dds()
    assert qos.ROSOUT.to_rosbag2()["durability"] == "transient_local"
    assert qos.DEFAULT.to_rosbag2()["deadline"] == {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE
    with pytest.raises(ValueError, match="reliability"):
        qos.QosProfile(reliability="sometimes")


def test_timer_deadlines_are_absolute_and_overruns_counted():
    clock = SimClock()
    calls = []
    clock.set_ns(1_000_000_000)
    tm = Timer(0.010, lambda: calls.append(clock.now_ns()), clock)
    for step in range(1, 6):       # advance sim time exactly one period at a time
        clock.set_ns(1_000_000_000 + step * 10_000_000)
        assert tm.due()
        tm.fire()
        assert not tm.due()
    assert len(calls) == 5 and tm.stats.overruns == 0
    clock.set_ns(clock.now_ns() + 35_000_000)  # the 1.06 s tick runs 2.5 periods late
    tm.fire()
    assert tm.stats.overruns == 2              # ticks 1.07 s and 1.08 s skipped and counted
    assert tm._next == 1_000_000_000 + 9 * 10_000_000  # still on the original grid


def test_a_cancelled_timer_restarts_as_a_one_shot_one_period_from_now():
    clock = SimClock()
    clock.set_ns(1_000_000_000)
    tm = Timer(0.004, lambda: None, clock)
    tm.cancel()
    clock.set_ns(1_010_000_000)
    assert not tm.due()                        # cancelled: never due
    tm.restart()
    assert not tm.due() and tm._next == 1_014_000_000
    clock.set_ns(1_014_000_000)
    assert tm.due()


def test_next_in_sets_the_next_deadline_from_the_callback_or_from_outside():
    clock = SimClock()
    clock.set_ns(1_000_000_000)
    tm = Timer(0.010, lambda: tm.next_in(0.003), clock)        # an event-timed loop
    clock.set_ns(1_010_000_000)
    tm.fire()
    assert tm._next == 1_013_000_000 and tm.stats.overruns == 0
    tm.callback = lambda: None
    clock.set_ns(1_013_000_000)
    tm.fire()
    assert tm._next == 1_023_000_000                           # then on the period from there
    tm.next_in(0.050)                                          # a watchdog pushed back from outside
    assert tm._next == 1_063_000_000
    clock.set_ns(1_062_000_000)
    assert not tm.due()
    tm.callback = lambda: 1 / 0
    clock.set_ns(1_063_000_000)
    with pytest.raises(ZeroDivisionError):                     # a failing callback is not swallowed
        tm.fire()
    assert tm._next == 1_073_000_000


def test_sim_clock_wait_until():
    clock = SimClock()
    threading.Timer(0.05, lambda: clock.set_ns(5)).start()
    assert clock.wait_until(5, timeout=2.0)
    assert not clock.wait_until(10, timeout=0.01)
