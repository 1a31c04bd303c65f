"""Lord 15-50 strain-gauge geometry and calibration (Volpe & Khosla 1993, sec. 5.3 / 6.2).

The Lord 15-50 reports eight strain-gauge values per set; the driver turns
them into six forces/torques with a 6x8 calibration matrix (sgtoft(), Fig 3).
The paper gives no matrix, so this module builds a documented one from a
Maltese-cross flexure, the classic layout for 8-gauge wrist sensors:

* four radial beams at 0, 90, 180, 270 deg in the sensor x-y plane, each
  joining the hub at radius ``r`` (``beam_radius_in``);
* every beam carries two gauge pairs: one senses the beam's in-plane shear
  ``f_t`` (along ``t_i = z x u_i``), one its out-of-plane shear ``f_z``;
* gauge order: ``[f_t1, f_z1, f_t2, f_z2, f_t3, f_z3, f_t4, f_z4]`` with beam
  1 along +x, 2 along +y, 3 along -x, 4 along -y.

Static equilibrium of the hub (derived here, not in the paper)::

    F   = sum_i (f_t,i t_i + f_z,i z)
    tau = sum_i r u_i x (f_t,i t_i + f_z,i z) = sum_i r (f_t,i z - f_z,i t_i)

gives ``w = A s`` with ``A`` 6x8 of rank 6. The flexure is statically
indeterminate (2-dimensional null space); for four identical beams the
load shares as the minimum-norm solution ``s = A^+ w``. The 8x6 "inverse
calibration" ``G`` (English wrench -> ADC counts) is ``k A^+`` with a
per-gauge gain mismatch and a few-% cross-coupling perturbation, as a real
sensor's would have; the factory calibration given to the driver is its
left inverse ``C = G^+`` (6x8, counts -> lbf, in*lbf), so ``C G = I_6``.

Units: the hardware talks English units (lbf, in*lbf) as the real one did;
the driver converts to SI (REP-103).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Newtons per pound-force (exact by definition of the lbf).
LBF_N = 4.4482216152605
#: Metres per inch (exact).
INCH_M = 0.0254
#: Newton-metres per inch-pound-force.
IN_LBF_NM = LBF_N * INCH_M
#: Per-component factor English wrench (lbf x3, in*lbf x3) -> SI (N x3, N*m x3).
ENGLISH_TO_SI = np.array([LBF_N] * 3 + [IN_LBF_NM] * 3)

N_GAUGES = 8
N_WRENCH = 6


@dataclass(frozen=True)
class LordCalibrationConfig:
    """Parameters of the emulated Lord 15-50 flexure and its calibration."""

    beam_radius_in: float = 1.0
    """Radius from sensor origin to the gauge section of each beam, inch.
    Assumed (the paper gives no geometry); sets the force/torque balance."""

    rated_force_lbf: float = 15.0
    """Rated force per axis, lbf. The model name 15-50 is read as 15 lbf /
    50 in*lbf (assumption; applied to all three force axes)."""

    rated_torque_in_lbf: float = 50.0
    """Rated torque per axis, in*lbf (see ``rated_force_lbf``)."""

    rated_fraction_of_adc: float = 0.4
    """Fraction of the ADC half-range the most loaded gauge reaches at the
    rated load on any single axis, -. Leaves head-room for combined loads and
    bias; beyond it the ADC saturates and the set is flagged overloaded."""

    adc_bits: int = 16
    """ADC resolution, bits (signed, two's complement). With 16 bits one count
    on every gauge moves a force axis by ~0.013 N, an order of magnitude below
    the ~0.1 N noise, as the paper reports (sec. 6.2: noise "an order of
    magnitude above the sensor resolution")."""

    cross_coupling: float = 0.03
    """Std of the random cross-coupling terms, relative to the largest entry
    of the ideal gauge matrix, -. A few % is typical of a factory sensor."""

    gain_mismatch: float = 0.05
    """Std of the relative per-gauge gain error, -."""

    seed: int = 1550
    """Seed of the flexure's "serial number": fixes gain and coupling errors,
    independent of the noise seed."""

    def __post_init__(self) -> None:
        if not 2 <= int(self.adc_bits) <= 24:
            raise ValueError(f"adc_bits must be in [2, 24], got {self.adc_bits}")
        for name in ("beam_radius_in", "rated_force_lbf", "rated_torque_in_lbf",
                     "rated_fraction_of_adc"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be finite and > 0, got {getattr(self, name)}")
        if self.cross_coupling < 0.0 or self.gain_mismatch < 0.0:
            raise ValueError("cross_coupling and gain_mismatch must be >= 0")

    @property
    def adc_min(self) -> int:
        """Lowest ADC code, counts."""
        return -(2 ** (self.adc_bits - 1))

    @property
    def adc_max(self) -> int:
        """Highest ADC code, counts."""
        return 2 ** (self.adc_bits - 1) - 1


def maltese_cross_equilibrium(beam_radius_in: float) -> np.ndarray:
    """Hub equilibrium ``w = A s`` of the Maltese cross (6x8, derived above).

    Columns: beam shear forces, lbf, in the gauge order of the module doc.
    Rows: Fx, Fy, Fz (lbf), Tx, Ty, Tz (in*lbf) at the sensor origin.
    """
    z = np.array([0.0, 0.0, 1.0])
    a = np.zeros((N_WRENCH, N_GAUGES))
    for i, ang in enumerate(np.deg2rad([0.0, 90.0, 180.0, 270.0])):
        u = np.array([np.cos(ang), np.sin(ang), 0.0])
        t = np.cross(z, u)
        # in-plane shear f_t along t_i, out-of-plane shear f_z along z
        a[:3, 2 * i] = t
        a[3:, 2 * i] = beam_radius_in * z
        a[:3, 2 * i + 1] = z
        a[3:, 2 * i + 1] = -beam_radius_in * t
    return a


@dataclass(frozen=True)
class LordCalibration:
    """The sensor's gauge matrix and its factory calibration (datasheet).

    Attributes
    ----------
    gauge_matrix : (8, 6) ndarray
        ``G``: English wrench (lbf, in*lbf) -> ideal ADC counts (before bias,
        noise, rounding). Full column rank.
    calibration : (6, 8) ndarray
        ``C = G^+``: ADC counts -> English wrench. The "calibration matrix"
        of sgtoft() step 2.
    config : LordCalibrationConfig
    """

    gauge_matrix: np.ndarray
    calibration: np.ndarray
    config: LordCalibrationConfig

    @property
    def calibration_si(self) -> np.ndarray:
        """(6, 8) counts -> SI wrench (N, N*m): step 2 and 3 folded, as the
        paper did to save time ("calibration matrix multiply and units
        conversion were combined")."""
        return ENGLISH_TO_SI[:, None] * self.calibration

    def force_per_count_n(self) -> float:
        """Force-axis std from independent 1-count-rms noise on every gauge, N.

        ``sqrt(mean_i ||C_si[i, :]||^2)`` over Fx, Fy, Fz: the sensor's force
        resolution in the sense of sec. 6.2, and the factor that turns gauge
        noise (counts) into force noise (N).
        """
        c = self.calibration_si
        return float(np.sqrt(np.mean(np.sum(c[:3] ** 2, axis=1))))


def build_calibration(cfg: LordCalibrationConfig | None = None) -> LordCalibration:
    """Build ``G`` (8x6) and ``C = G^+`` (6x8) for a Maltese-cross Lord 15-50.

    Raises ValueError if the perturbed ``G`` is not of full column rank.
    """
    cfg = cfg or LordCalibrationConfig()
    a = maltese_cross_equilibrium(cfg.beam_radius_in)
    ideal = np.linalg.pinv(a)  # 8x6: minimum-norm load share of 4 equal beams
    # counts per lbf of beam shear: rated single-axis load -> rated fraction of range
    rated = np.diag([cfg.rated_force_lbf] * 3 + [cfg.rated_torque_in_lbf] * 3)
    worst = np.max(np.abs(ideal @ rated))
    k = cfg.rated_fraction_of_adc * cfg.adc_max / worst
    rng = np.random.default_rng(cfg.seed)
    coupling = cfg.cross_coupling * np.max(np.abs(ideal)) * rng.standard_normal(ideal.shape)
    gains = 1.0 + cfg.gain_mismatch * rng.standard_normal(N_GAUGES)
    g = k * gains[:, None] * (ideal + coupling)
    if np.linalg.matrix_rank(g) != N_WRENCH:
        raise ValueError("gauge matrix lost full column rank; change seed or cross_coupling")
    c = np.linalg.pinv(g)
    g.setflags(write=False)
    c.setflags(write=False)
    return LordCalibration(gauge_matrix=g, calibration=c, config=cfg)
