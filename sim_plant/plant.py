"""The simulated PUMA 560 with flexible joints: the graph's physical plant.

Inputs (per control period, zero-order hold): amplifier voltages U [V], one
per joint (Pfeffer et al. 1989 eq (17): gamma_m = k_m g_a U).
State: link q, v; motor theta_m, w_m (flexible) -- see ``integrator``.
Outputs (:class:`PlantOutput`): encoder motor angles and the link angles
they imply, encoder-differenced link speeds, joint torque sensor voltages,
true joint torques, the true wrench at the wrist sensor frame (tool weight
included), contact state, sensor-frame pose.

Physics is Pinocchio (ABA, FK, Jacobians, energies); this module adds the
drives (``transmission``, ``actuator_limit``), sensors and contact.

Usage::

    plant = Plant(PlantConfig())            # PUMA 560, 5 kHz, seed 0
    plant.reset(q0)                          # at rest, shafts preloaded by gravity
    out = plant.step_control_period(plant.gravity_comp_voltage(q0), 0.002)

Invalid commands (wrong length, NaN/inf) raise ValueError and leave the
state untouched; the node then applies zero volts instead.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from robot_models import RobotModel, puma560, sized_torque_sensors
from sim_plant.contact import ContactEnvironment
from sim_plant.encoder import quantise_angle
from sim_plant.integrator import ArmCore
from robot_models.tool import ToolParams, with_tool
from sim_plant.tool import sensor_wrench
from sim_plant.torque_sensor import TorqueSensorBank, TorqueSensorParams
from sim_plant.transmission import (DriveArrays, JointDrive, pfeffer_joint3,
                                    puma560_drives)


@dataclass(frozen=True)
class ModelMismatch:
    """The simulated robot differs from the robot data the controllers use, as a real arm does.

    Each factor multiplies the nominal value; ``spread`` draws an extra factor per joint/link
    uniformly in [1 - spread, 1 + spread] (seeded), so no two joints are off by the same amount.
    Identity (all 1, spread 0) leaves the plant exactly the robot data."""

    inertia: float = 1.0
    """Link masses and rotational inertias [-]."""
    friction: float = 1.0
    """Motor Coulomb, stiction and viscous friction, link viscous friction [-]."""
    sensor_gain: float = 1.0
    """True joint torque sensor gain g_s relative to the nominal one the servo divides by [-]."""
    spread: float = 0.0
    """Per-joint random spread of every factor, in [0, 0.9] [-]."""
    seed: int = 0
    """Seed of the per-joint draws."""

    def __post_init__(self):
        if not all(np.isfinite(x) and x > 0 for x in (self.inertia, self.friction, self.sensor_gain)):
            raise ValueError("mismatch factors must be finite and > 0")
        if not 0.0 <= self.spread <= 0.9:
            raise ValueError(f"mismatch spread must be in [0, 0.9], got {self.spread}")

    def factors(self, nv: int) -> dict[str, np.ndarray]:
        """Per-joint factors {'inertia', 'friction', 'sensor_gain'} (arrays of length nv)."""
        rng = np.random.default_rng(self.seed)
        draw = lambda: 1.0 + self.spread * rng.uniform(-1.0, 1.0, nv)
        return {"inertia": self.inertia * draw(), "friction": self.friction * draw(),
                "sensor_gain": self.sensor_gain * draw()}

    def apply(self, model: pin.Model, drives: list, sensors: list) -> tuple[list, list]:
        """Scale ``model``'s link inertias in place; return scaled copies of drives and sensors."""
        f = self.factors(model.nv)
        for j in range(1, model.njoints):
            k = f["inertia"][j - 1]
            y = model.inertias[j]
            model.inertias[j] = pin.Inertia(k * y.mass, y.lever.copy(), k * y.inertia.copy())
        drives = [replace(d, coulomb=d.coulomb * k, stiction=d.stiction * k, motor_viscous=d.motor_viscous * k,
                          link_viscous=d.link_viscous * k) for d, k in zip(drives, f["friction"])]
        sensors = [replace(s, gain=s.gain * k) for s, k in zip(sensors, f["sensor_gain"])]
        return drives, sensors


@dataclass
class PlantConfig:
    """Everything that defines a plant instance."""

    robot: RobotModel = field(default_factory=lambda: puma560(with_motor_inertia=False))
    """Link-side rigid-body model (motor inertia is added by the plant)."""
    drives: list | None = None
    """JointDrive per joint; None -> :func:`puma560_drives` for a 6-joint
    robot, else Table II joint 3 for every joint."""
    rigid: bool = False
    """True: infinitely stiff shafts (rotor inertia becomes armature J_m N^2)."""
    sensors: list | TorqueSensorParams | None = None
    """TorqueSensorParams per joint, or one for all; None -> each sized to its drive
    (``robot_models.sized_torque_sensors``; Table II for a Pfeffer joint-3 drive)."""
    tool: ToolParams = field(default_factory=ToolParams)
    """Tool beyond the wrist force sensor (Volpe & Khosla m_e, l_e)."""
    contact: ContactEnvironment = field(default_factory=ContactEnvironment)
    """Surfaces the tool tip can touch (empty: free space)."""
    sensor_frame: str | None = None
    """Frame of the wrist force sensor; None -> the robot's ee_frame."""
    rate_hz: float = 5000.0
    """Internal integration rate [Hz]."""
    seed: int = 0
    """Seed of the sensor-noise generator (bit-for-bit repeatable runs)."""
    joint_limits: bool = True
    """Joint stops at the robot data's joint ranges (PUMA 560: Corke's qlim); hits are counted."""
    mismatch: ModelMismatch | None = None
    """How the simulated arm differs from the robot data (None: it is the robot data)."""


@dataclass
class PlantOutput:
    """Plant readings at the end of one control period (arrays of length nv)."""

    time: float
    """Simulated time [s] since reset."""
    motor_angle: np.ndarray
    """Encoder-quantised motor angles theta_m [rad]."""
    position: np.ndarray
    """Link angles derived from the encoders, theta_m / N [rad]."""
    velocity: np.ndarray
    """Link speeds from encoder differences over the period [rad/s]."""
    torque_sensor_voltage: np.ndarray
    """Joint torque sensor outputs V_s [V] (Pfeffer eq 18 + imperfections)."""
    torque_measured: np.ndarray
    """V_s / g_s [N m], the joint torques the sensors imply."""
    joint_torque: np.ndarray
    """True transmitted joint torques gamma [N m] (eq 16)."""
    motor_torque: np.ndarray
    """Delivered motor torques [N m] (eq 17 after the Lawrence limit)."""
    wrench_force: np.ndarray
    """True force the tool exerts on the wrist sensor [N], sensor axes."""
    wrench_torque: np.ndarray
    """True torque about the sensor origin [N m], sensor axes."""
    wrench_frame: str
    """Name of the sensor frame the wrench is expressed in."""
    in_contact: bool
    """Tool tip touches a surface."""
    penetration: float
    """Deepest penetration [m]."""
    normal_force: float
    """Normal contact force magnitude [N]."""
    contact_force_world: np.ndarray
    """Force of the environment on the tool tip [N], world axes."""
    sensor_position: np.ndarray
    """Sensor-frame origin in world [m]."""
    sensor_rotation: np.ndarray
    """Sensor-frame orientation in world (3x3)."""
    q_true: np.ndarray
    """True link angles [rad]."""
    v_true: np.ndarray
    """True link speeds [rad/s]."""
    motor_angle_true: np.ndarray
    """True motor angles [rad]."""
    motor_velocity_true: np.ndarray
    """True motor speeds [rad/s]."""


class Plant:
    """The flexible-joint arm, stepped one control period at a time."""

    def __init__(self, config: PlantConfig | None = None):
        cfg = config if config is not None else PlantConfig()
        self.config = cfg
        robot = cfg.robot
        nv = robot.nv
        if robot.nq != nv:
            raise ValueError("only robots with nq == nv (revolute/prismatic) are supported")
        drives = cfg.drives
        if drives is None:
            drives = puma560_drives() if nv == 6 else [pfeffer_joint3() for _ in range(nv)]
        if len(drives) != nv or not all(isinstance(d, JointDrive) for d in drives):
            raise ValueError(f"need {nv} JointDrive entries, got {len(drives)}")
        sensors = cfg.sensors
        if sensors is None:
            sensors = sized_torque_sensors(drives)
        if isinstance(sensors, TorqueSensorParams):
            sensors = [sensors] * nv
        if len(sensors) != nv:
            raise ValueError(f"need {nv} TorqueSensorParams, got {len(sensors)}")
        if not cfg.rate_hz > 0:
            raise ValueError("rate_hz must be > 0")
        self.nv = nv
        self.drives = list(drives)
        self._sensor_params = list(sensors)
        self.dt = 1.0 / cfg.rate_hz
        self.sensor_frame = cfg.sensor_frame or robot.ee_frame
        model, self._fid, self._tip = with_tool(robot, self.sensor_frame, cfg.tool)
        self._nominal_gain = np.array([x.gain for x in self._sensor_params])
        if cfg.mismatch is not None:
            self.drives, self._sensor_params = cfg.mismatch.apply(model, self.drives, self._sensor_params)
        self._arrays = DriveArrays.from_drives(self.drives)
        limits = (model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()) if cfg.joint_limits else None
        self._core = ArmCore(model, self._arrays, cfg.rigid, self.dt, limits=limits,
                             contact=cfg.contact, tip_frame=self._tip)
        self.model = self._core.model
        self._data = self.model.createData()
        self._gravity = self.model.gravity.linear.copy()
        self.reset(robot.q_home if robot.q_home is not None else np.zeros(nv))

    # -------------------------------------------------------------- helpers
    def _vec(self, x, name: str) -> np.ndarray:
        a = np.asarray(x, dtype=float).reshape(-1)
        if a.size != self.nv:
            raise ValueError(f"{name} must have length {self.nv}, got {a.size}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} contains NaN or inf")
        return a

    def gravity_torque(self, q) -> np.ndarray:
        """g(q) [N m] of the plant's own model (tool included), Pinocchio."""
        return pin.computeGeneralizedGravity(self.model, self._data, self._vec(q, "q")).copy()

    def gravity_comp_voltage(self, q) -> np.ndarray:
        """Amplifier voltages U [V] whose motor torque holds g(q): U = g / (N k_m g_a)."""
        a = self._arrays
        return self.gravity_torque(q) / (a.n * a.kmga)

    def energy(self) -> float:
        """Total mechanical energy [J] (see ``ArmCore.energy``)."""
        return self._core.energy()

    @property
    def time(self) -> float:
        """Simulated time [s] since reset."""
        return self._core.steps * self.dt

    # ---------------------------------------------------------------- reset
    def reset(self, q0, v0=None, preload_gravity: bool = True) -> PlantOutput:
        """Restart at link angles q0 [rad] (speeds v0 [rad/s], default 0).

        preload_gravity: twist each shaft by g(q0)/(N^2 k_s) so that with
        gravity-compensating voltages the arm starts in equilibrium.
        Re-seeds the sensor noise generator with ``config.seed``.
        """
        q0 = self._vec(q0, "q0")
        v0 = np.zeros(self.nv) if v0 is None else self._vec(v0, "v0")
        a = self._arrays
        thm = a.n * q0
        if preload_gravity and not self.config.rigid:
            thm = thm + self.gravity_torque(q0) / (a.n * a.ks)
        self._core.set_state(q0, v0, thm, a.n * v0)
        self._core.steps = 0
        if self.config.rigid:
            self._core.gamma = self.gravity_torque(q0) if preload_gravity else np.zeros(self.nv)
        self._sensors = TorqueSensorBank(self._sensor_params,
                                         np.random.default_rng(self.config.seed))
        self._sensors.reset(self._core.gamma)
        self._enc_prev = quantise_angle(self._core.thm, a.counts)
        return self._output(period_s=None)

    # ----------------------------------------------------------------- step
    def steps_per_period(self, period_s: float) -> int:
        """Internal steps in one control period; ValueError unless whole."""
        if not np.isfinite(period_s) or period_s <= 0:
            raise ValueError(f"period_s must be a positive finite number, got {period_s}")
        k = int(round(period_s * self.config.rate_hz))
        if k < 1 or abs(k - period_s * self.config.rate_hz) > 1e-6:
            raise ValueError(f"period_s={period_s} is not a whole number of "
                             f"{self.dt:g} s internal steps")
        return k

    def step_control_period(self, u_volts, period_s: float) -> PlantOutput:
        """Hold amplifier voltages U [V] (ZOH) for period_s [s] and integrate.

        Raises ValueError (state unchanged) on a wrong-length or non-finite
        command, or a period that is not a whole number of internal steps.
        """
        u = self._vec(u_volts, "u_volts")
        k = self.steps_per_period(period_s)
        self._core.step(u, k)
        return self._output(period_s)

    # --------------------------------------------------------------- output
    def _output(self, period_s: float | None) -> PlantOutput:
        c, a = self._core, self._arrays
        enc = quantise_angle(c.thm, a.counts)
        vel = np.zeros(self.nv) if period_s is None else (enc - self._enc_prev) / (a.n * period_s)
        self._enc_prev = enc
        v_s, t_meas = self._sensors.measure(c.gamma, c.q)
        if self.config.mismatch is not None:
            t_meas = v_s / self._nominal_gain               # what a driver with the nominal g_s reports
        pin.framesForwardKinematics(self.model, self._data, c.q)
        x_s = self._data.oMf[self._fid]
        rot, pos = x_s.rotation.copy(), x_s.translation.copy()
        st = c.contact_state
        f, t = sensor_wrench(rot, pos, self.config.tool, self._gravity, st.force)
        return PlantOutput(
            time=self.time, motor_angle=enc, position=enc / a.n, velocity=vel,
            torque_sensor_voltage=v_s, torque_measured=t_meas,
            joint_torque=c.gamma.copy(), motor_torque=c.tau_del.copy(),
            wrench_force=f, wrench_torque=t, wrench_frame=self.sensor_frame,
            in_contact=st.in_contact, penetration=st.penetration,
            normal_force=st.normal_force, contact_force_world=st.force.copy(),
            sensor_position=pos, sensor_rotation=rot, q_true=c.q.copy(),
            v_true=c.v.copy(), motor_angle_true=c.thm.copy(),
            motor_velocity_true=c.wm.copy())

    def contact_jacobian(self, q) -> np.ndarray:
        """3 x nv translational Jacobian of the tool tip at q (world axes)."""
        q = self._vec(q, "q")
        jac = pin.computeFrameJacobian(self.model, self._data, q, self._tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.asarray(jac).reshape(6, -1)[:3].copy()      # (1-D from Pinocchio when nv = 1)

    @property
    def limit_hits(self) -> np.ndarray:
        """Internal steps each joint has spent against its stop since construction [-]."""
        return self._core.limit_hits.copy()

    def tool_tip_position(self) -> np.ndarray:
        """World position [m] of the tool tip at the current state."""
        pin.framesForwardKinematics(self.model, self._data, self._core.q)
        return self._data.oMf[self._tip].translation.copy()
