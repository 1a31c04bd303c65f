"""SIGKILL / SIGSTOP each node of the torque loop during a run (issue 17 items 2-3): the others reach
their safe state within the stated time, a restarted node rejoins without restarting the others,
and the recorder (``fgraph bag record``) lost nothing it had received.

Stated times (torque_servo/watchdog.py, sim_plant/node.py):
- commander gone -> torque_servo's amplifier command is exactly 0 V no later than
  (command_timeout + 1) T + ramp_time after the last valid command (lockstep: plant time, exact);
- torque_servo gone -> sim_plant applies 0 V to every period once the last command is older than
  command_timeout (realtime, on the shared system clock; 3 T default) or, in lockstep, to every
  step after lockstep_timeout of wall time;
- sim_plant gone -> torque_servo's sensor goes stale -> ramp -> exactly 0 V, watchdog "stopped".
"""
import signal
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from torque_loop_rig import COMMAND_TIMEOUT, PERIOD, PERIOD_NS, RAMP_TIME, TorqueLoop  # noqa: E402

from force_graph.node import Node  # noqa: E402


def _probe(domain_id):
    return Node("fault_probe", domain_id=domain_id, install_signal_handlers=False)


def test_kill_commander_lockstep_servo_reaches_zero_volts_in_stated_time_then_resumes(graph, domain_id, tmp_path):
    with _probe(domain_id) as probe:
        loop = TorqueLoop(graph, probe, tmp_path / "bag", "lockstep")
        loop.wait_running(150)
        loop.kill(loop.commander)
        stated_ns = int(round(((COMMAND_TIMEOUT + 1) * PERIOD + RAMP_TIME) * 1e9))
        # the probe may not have processed the commander's last commands yet (a loaded machine): let the
        # loop run on, then take the last command; once it ran past that one too, judge
        for what in ("the loop to run on after the kill", "the loop to run past the stated time"):
            t_last = max(loop.cmd)                               # plant time of the last command seen
            loop.spin_until(lambda: loop.act and loop.act[-1][0] > t_last + stated_ns + 50 * PERIOD_NS, 30, what)
        assert max(loop.cmd) == t_last                           # no command after the kill
        after = [(t, u) for t, u in loop.act if t > t_last + stated_ns]
        assert after and all(u == (0.0,) for _, u in after), after[:5]
        ramp = [(t, u) for t, u in loop.act if t_last < t <= t_last + stated_ns]
        assert any(u != (0.0,) for _, u in ramp)                 # it ramped, it did not jump to 0
        d = loop.fresh_diag("/torque_servo")
        assert d["watchdog"] == "stopped" and int(d["watchdog_trips"]) == 1, d
        assert int(d["lockstep_wait_timeouts"]) == 1             # waited once, then went on without
        assert loop.servo.alive and loop.plant.alive and loop.rec.alive

        n_before = len(loop.act)                                  # a restarted commander is followed again
        loop.commander = loop.start_commander()
        loop.spin_until(lambda: sum(1 for _, u in loop.act[n_before:] if u != (0.0,)) >= 50, 60,
                        "driven periods after the restart")
        assert loop.fresh_diag("/torque_servo")["watchdog"] == "ok"
        assert loop.servo.alive and loop.plant.alive
        loop.assert_recorder_lost_nothing()


def test_kill_servo_realtime_plant_amplifier_watchdog_zero_volts(graph, domain_id, tmp_path):
    with _probe(domain_id) as probe:
        loop = TorqueLoop(graph, probe, tmp_path / "bag", "realtime")
        loop.wait_running(200)

        def driven() -> tuple[int, dict, dict]:
            d0, d1 = loop.fresh_diag("/sim_plant"), loop.fresh_diag("/sim_plant")
            return ((int(d1["steps"]) - int(d0["steps"])) - (int(d1["stale_command_periods"])
                                                             - int(d0["stale_command_periods"])), d0, d1)
        # periods with a fresh command before the kill (a starved realtime loop may miss every period of a
        # diagnostics window on a loaded machine: wait for a window in which it drove the plant)
        for _ in range(20):
            n, d0, d1 = driven()
            if n > 0:
                break
        assert n > 0, (d0, d1)
        loop.kill(loop.servo)
        a = loop.fresh_diag("/sim_plant")                         # published after the kill
        b = loop.fresh_diag("/sim_plant")
        steps = int(b["steps"]) - int(a["steps"])
        stale = int(b["stale_command_periods"]) - int(a["stale_command_periods"])
        assert steps > 0 and stale == steps, (a, b)               # every period since: 0 V (amplifier watchdog)
        assert loop.fresh_diag("/sim_plant")  # still publishing
        assert loop.plant.alive and loop.commander.alive and loop.rec.alive
        loop.assert_recorder_lost_nothing()


def test_kill_servo_lockstep_plant_steps_at_zero_volts_after_its_timeout(graph, domain_id, tmp_path):
    with _probe(domain_id) as probe:
        loop = TorqueLoop(graph, probe, tmp_path / "bag", "lockstep")
        loop.wait_running(100)
        loop.kill(loop.servo)
        a = loop.fresh_diag("/sim_plant")
        b = loop.fresh_diag("/sim_plant")
        steps = int(b["steps"]) - int(a["steps"])
        timeouts = int(b["lockstep_timeouts"]) - int(a["lockstep_timeouts"])
        assert steps > 0 and timeouts == steps, (a, b)            # each step: 0 V after lockstep_timeout
        assert loop.plant.alive and loop.commander.alive and loop.rec.alive
        loop.assert_recorder_lost_nothing()


def test_kill_plant_realtime_servo_sensor_watchdog_zero_volts(graph, domain_id, tmp_path):
    with _probe(domain_id) as probe:
        loop = TorqueLoop(graph, probe, tmp_path / "bag", "realtime")
        loop.wait_running(200)
        loop.kill(loop.plant)
        n = len(loop.act)
        loop.spin_until(lambda: len(loop.act) > n + 100 and all(u == (0.0,) for _, u in loop.act[-50:]), 30,
                        "50 consecutive 0 V commands")
        d = loop.fresh_diag("/torque_servo")
        assert d["watchdog"] == "stopped" and int(d["watchdog_trips"]) >= 1, d
        assert loop.servo.alive and loop.commander.alive and loop.rec.alive
        loop.assert_recorder_lost_nothing()


def test_sigstop_servo_past_the_amplifier_deadline_then_sigcont(graph, domain_id, tmp_path):
    with _probe(domain_id) as probe:
        loop = TorqueLoop(graph, probe, tmp_path / "bag", "realtime")
        loop.wait_running(200)
        a = loop.fresh_diag("/sim_plant")
        loop.servo.signal(signal.SIGSTOP)
        try:
            # stopped far past command_timeout (3 T): the plant counts >= 100 zero-volt periods
            loop.spin_until(lambda: loop.diag.int("/sim_plant", "stale_command_periods")
                            >= int(a["stale_command_periods"]) + 100, 30, "100 zero-volt periods")
            assert loop.plant.alive
        finally:
            loop.servo.signal(signal.SIGCONT)
        n = len(loop.act)
        loop.spin_until(lambda: sum(1 for _, u in loop.act[n:] if any(u)) >= 100, 60, "driven periods after SIGCONT")
        for _ in range(20):     # a window in which the plant was driven (a starved realtime loop on a
            b = loop.fresh_diag("/sim_plant")          # loaded machine may miss every period of one)
            c = loop.fresh_diag("/sim_plant")
            fresh = (int(c["steps"]) - int(b["steps"])) - (int(c["stale_command_periods"])
                                                            - int(b["stale_command_periods"]))
            if fresh > 0:
                break
        assert fresh > 0, (b, c)                                  # the plant is driven again
        loop.spin_until(lambda: loop.diag.get("/torque_servo", "watchdog") == "ok", 30, "servo watchdog ok")
        assert loop.servo.alive and loop.plant.alive and loop.commander.alive
        loop.assert_recorder_lost_nothing()


def test_sigstop_commander_lockstep_past_the_wait_then_sigcont(graph, domain_id, tmp_path):
    with _probe(domain_id) as probe:
        loop = TorqueLoop(graph, probe, tmp_path / "bag", "lockstep")
        loop.wait_running(100)
        loop.commander.signal(signal.SIGSTOP)
        try:
            stated_ns = int(round(((COMMAND_TIMEOUT + 1) * PERIOD + RAMP_TIME) * 1e9))
            # as for the kill above: the probe may still hold commands sent before the stop (a loaded
            # machine); let the loop run on, take the last command, and judge once it ran past that one too
            for what in ("the plant to run on after the stop", "the plant to run past the stated time"):
                t_last = max(loop.cmd)
                loop.spin_until(lambda: loop.act and loop.act[-1][0] > t_last + stated_ns + 20 * PERIOD_NS, 30, what)
            assert max(loop.cmd) == t_last                       # no command while stopped
            after = [(t, u) for t, u in loop.act if t > t_last + stated_ns]
            assert after and all(u == (0.0,) for _, u in after), [x for x in after if x[1] != (0.0,)][:5]
        finally:
            loop.commander.signal(signal.SIGCONT)
        n = len(loop.act)
        loop.spin_until(lambda: sum(1 for _, u in loop.act[n:] if any(u)) >= 50, 60, "driven periods after SIGCONT")
        assert loop.servo.alive and loop.plant.alive and loop.commander.alive
        loop.assert_recorder_lost_nothing()
