"""Parameters of the dimensionless helical gear pair (the documentation, "The model")."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace


@dataclass(frozen=True)
class Wheel:
    """One wheel of the pair, for :meth:`GearParams.from_physical` (SI units).

    Attributes
    ----------
    mass : float
        [kg]
    inertia : float
        Polar moment of inertia [kg m^2].
    base_radius : float
        [m]
    """

    mass: float
    inertia: float
    base_radius: float


@dataclass(frozen=True)
class Mesh:
    """The mesh, for :meth:`GearParams.from_physical` (SI units).

    Attributes
    ----------
    stiffness_mean, stiffness_amplitude : float
        Mesh stiffness mean ``K_hm`` and amplitude ``K_ha`` [N/m].
    damping : float
        Mesh damping ``c_h`` [N s/m].
    backlash : float
        Total backlash ``2b`` [m].
    error_amplitude : float
        Transmission-error amplitude ``e`` [m].
    """

    stiffness_mean: float
    stiffness_amplitude: float
    damping: float
    backlash: float
    error_amplitude: float


@dataclass(frozen=True)
class Bearings:
    """The bearings, for :meth:`GearParams.from_physical` (SI units).

    Attributes
    ----------
    stiffness : (float, float, float, float)
        ``(k_y1, k_z1, k_y2, k_z2)`` [N/m].
    damping : (float, float, float, float)
        ``(c_y1, c_z1, c_y2, c_z2)`` [N s/m].
    forces : (float, float)
        ``(F_b1, F_b2)`` [N].
    """

    stiffness: tuple
    damping: tuple
    forces: tuple = (0.0, 0.0)


@dataclass(frozen=True)
class GearParams:
    r"""Dimensionless parameters of the 6-DOF helical gear pair; defaults are the paper's table.

    Displacements are divided by the half-backlash, time is ``t = omega_n tau``.

    The coupling ratios ``coupling_pinion = m_c/m_1`` and ``coupling_gear = m_c/m_2``
    are **inferred, not given by the paper**: the scaling gives ``z_i5 = (m_c/m_i) z55``
    and ``k_i5(t) = (m_c/m_i) k55(t)``, and the table's ``z_i5/z55 = 0.012/0.05``
    fixes ``m_c/m_i = 0.24`` (two identical solid discs would give 0.25). They
    multiply the time-varying mesh stiffness ``k55(t) = 1 - eps cos(w t)`` in
    the bearing equations: ``k15 = k25 = coupling_pinion k55``,
    ``k35 = k45 = coupling_gear k55``.

    Attributes
    ----------
    eps : stiffness-variation amplitude (the bifurcation parameter), in [0, 1]
    b : dimensionless half-backlash (1 by construction of the scaling)
    Fe : transmission-error amplitude; FT : mean tangential (mesh) force
    Fb1, Fb2 : bearing forces on pinion and gear
    z11, z22, z33, z44 : bearing damping ratios (y1, z1, y2, z2); z55 : mesh damping ratio
    z15, z25, z35, z45 : mesh-to-bearing damping couplings
    k11, k22, k33, k44 : bearing stiffnesses
    w : mesh frequency; beta_deg : helix angle in degrees; phi_h : error phase (rad)
    coupling_pinion, coupling_gear : ``m_c/m_1`` and ``m_c/m_2`` (inferred, see above)
    """

    eps: float = 0.2
    b: float = 1.0
    Fe: float = 0.05
    FT: float = 0.01
    Fb1: float = 0.2
    Fb2: float = 0.2
    z11: float = 0.01
    z22: float = 0.01
    z33: float = 0.01
    z44: float = 0.01
    z55: float = 0.05
    z15: float = 0.012
    z25: float = 0.012
    z35: float = 0.012
    z45: float = 0.012
    k11: float = 1.5
    k22: float = 1.5
    k33: float = 1.5
    k44: float = 1.5
    w: float = 0.35
    beta_deg: float = 15.0
    phi_h: float = 0.0
    coupling_pinion: float = 0.24
    coupling_gear: float = 0.24

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"GearParams.{f.name} must be a finite number; got {v!r}")
            object.__setattr__(self, f.name, float(v))
        check_eps(self.eps, "GearParams.eps")
        for name in ("z11", "z22", "z33", "z44", "z55", "z15", "z25", "z35", "z45"):
            if getattr(self, name) < 0:
                raise ValueError(f"GearParams.{name} (damping) must be >= 0; got {getattr(self, name)}")
        for name in ("k11", "k22", "k33", "k44", "b", "w"):
            if getattr(self, name) <= 0:
                raise ValueError(f"GearParams.{name} must be > 0; got {getattr(self, name)}")
        if not 0.0 <= self.beta_deg < 90.0:
            raise ValueError(f"GearParams.beta_deg (helix angle) must be in [0, 90) degrees; got {self.beta_deg}")
        for name in ("coupling_pinion", "coupling_gear"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"GearParams.{name} (m_c/m_i) must be in [0, 1]; got {getattr(self, name)}")

    def replace(self, **changes) -> GearParams:
        """A copy with ``changes`` applied (validated again).

        Parameters
        ----------
        **changes
            Fields and their new values.

        Returns
        -------
        GearParams
        """
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(
                f"unknown GearParams field(s) {sorted(unknown)}; allowed: {[f.name for f in fields(self)]}"
            )
        return replace(self, **changes)

    def as_model(self):
        """The helical gear of these parameters, from its static equilibrium: what an analysis runs when
        given a ``GearParams`` (:class:`stochgear.models.gear.pair.Gear` names another form or start).

        Returns
        -------
        stochgear.models.gear.pair.Gear
        """
        from stochgear.models.gear.pair import Gear

        return Gear(self)

    def to_dict(self) -> dict:
        """Every parameter by name (for manifests and configuration files).

        Returns
        -------
        dict of str to float
        """
        return asdict(self)

    @property
    def period(self) -> float:
        """Mesh period ``T = 2 pi / w``.

        Returns
        -------
        float
        """
        return 2.0 * math.pi / self.w

    @property
    def tan_beta(self) -> float:
        """``tan`` of the helix angle.

        Returns
        -------
        float
        """
        return math.tan(math.radians(self.beta_deg))

    @staticmethod
    def physical_scales(*, pinion: Wheel, gear: Wheel, mesh: Mesh):
        r"""The physical units of the dimensionless gear of :meth:`from_physical`: its force and time scales.

        One unit of the dimensionless mesh force ``k55 f(x9) + 2 z55 x10`` is ``K_hm b`` newtons (``b`` the
        half-backlash) and one unit of time is ``1 / omega_n`` seconds, ``omega_n = sqrt(K_hm / m_c)``. The
        fatigue analysis takes them to count a physical load and give the life in hours.

        Parameters
        ----------
        pinion, gear : Wheel
        mesh : Mesh
            As for :meth:`from_physical`.

        Returns
        -------
        stochgear.analysis.damage.Scales
        """
        from stochgear.analysis.damage import Scales

        I1, r1, I2, r2 = pinion.inertia, pinion.base_radius, gear.inertia, gear.base_radius
        given = dict(I1=I1, I2=I2, r1=r1, r2=r2, k_mesh_mean=mesh.stiffness_mean, backlash=mesh.backlash)
        for name, v in given.items():
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"physical_scales: {name} must be > 0; got {v}")
        m_c = I1 * I2 / (I1 * r2**2 + I2 * r1**2)
        omega_n = math.sqrt(mesh.stiffness_mean / m_c)
        return Scales(force=mesh.stiffness_mean * mesh.backlash / 2.0, time=1.0 / omega_n)

    @classmethod
    def from_physical(
        cls,
        *,
        pinion: Wheel,
        gear: Wheel,
        mesh: Mesh,
        bearings: Bearings,
        torque: float,
        mesh_frequency: float,
        beta_deg: float = 15.0,
        phi_h: float = 0.0,
    ) -> GearParams:
        r"""Dimensionless parameters from physical gear data (SI units).

        Inputs: each wheel's mass ``m_i`` [kg], polar inertia ``I_i`` [kg m^2] and base radius ``r_i`` [m]
        (:class:`Wheel`); the mesh stiffness mean ``K_hm`` and amplitude ``K_ha`` [N/m], its damping ``c_h``
        [N s/m], the total backlash ``2b`` [m] and the transmission-error amplitude ``e`` [m] (:class:`Mesh`);
        the bearing stiffnesses ``(k_y1, k_z1, k_y2, k_z2)`` [N/m], dampings ``(c_y1, c_z1, c_y2, c_z2)``
        [N s/m] and forces ``(F_b1, F_b2)`` [N] (:class:`Bearings`); the input torque ``T1`` [N m] on the
        pinion; the mesh frequency ``Omega`` [rad/s].

        Conversion (half-backlash ``b``, equivalent mesh mass ``m_c``)::

            m_c     = I1 I2 / (I1 r2^2 + I2 r1^2)          [kg]
            omega_n = sqrt(K_hm / m_c)                      [rad/s],  t = omega_n tau
            w       = Omega / omega_n
            eps     = K_ha / K_hm
            z55     = c_h / (2 m_c omega_n),   z_ii = c_i / (2 m_i omega_n)
            k_ii    = k_i / (m_i omega_n^2)
            z_i5    = (m_c / m_i) z55,         k_i5 = (m_c / m_i) k55(t)
            FT      = (T1 / r1) / (K_hm b)    (mean mesh force over K_hm b)
            Fe      = e / b
            Fb_i    = F_bi / (m_i omega_n^2 b)

        with ``m_i = m1`` for y1, z1 and ``m2`` for y2, z2.

        Parameters
        ----------
        pinion, gear : Wheel
            Mass, polar inertia and base radius of each wheel.
        mesh : Mesh
            Stiffness mean and amplitude, damping, total backlash and transmission-error amplitude.
        bearings : Bearings
            Stiffnesses, dampings and forces of the four bearing directions.
        torque : float
            Input torque ``T1`` on the pinion [N m].
        mesh_frequency : float
            Mesh frequency ``Omega`` [rad/s].
        beta_deg : float
            Helix angle [degrees].
        phi_h : float
            Phase of the transmission error [rad].

        Returns
        -------
        GearParams
        """
        m1, I1, r1 = pinion.mass, pinion.inertia, pinion.base_radius
        m2, I2, r2 = gear.mass, gear.inertia, gear.base_radius
        k_mesh_mean, k_mesh_amplitude, c_mesh = mesh.stiffness_mean, mesh.stiffness_amplitude, mesh.damping
        backlash, error_amplitude = mesh.backlash, mesh.error_amplitude
        k_bearing, c_bearing, bearing_forces = bearings.stiffness, bearings.damping, bearings.forces
        values = dict(
            m1=m1,
            m2=m2,
            I1=I1,
            I2=I2,
            r1=r1,
            r2=r2,
            k_mesh_mean=k_mesh_mean,
            backlash=backlash,
            mesh_frequency=mesh_frequency,
        )
        for name, v in values.items():
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"from_physical: {name} must be > 0; got {v}")
        b = backlash / 2.0
        m_c = I1 * I2 / (I1 * r2**2 + I2 * r1**2)
        omega_n = math.sqrt(k_mesh_mean / m_c)
        z55 = c_mesh / (2.0 * m_c * omega_n)
        masses = (m1, m1, m2, m2)
        z_b = [c / (2.0 * m * omega_n) for c, m in zip(c_bearing, masses)]
        k_b = [k / (m * omega_n**2) for k, m in zip(k_bearing, masses)]
        ratio_p, ratio_g = m_c / m1, m_c / m2
        return cls(
            eps=k_mesh_amplitude / k_mesh_mean,
            b=1.0,
            Fe=error_amplitude / b,
            FT=(torque / r1) / (k_mesh_mean * b),
            Fb1=bearing_forces[0] / (m1 * omega_n**2 * b),
            Fb2=bearing_forces[1] / (m2 * omega_n**2 * b),
            z11=z_b[0],
            z22=z_b[1],
            z33=z_b[2],
            z44=z_b[3],
            z55=z55,
            z15=ratio_p * z55,
            z25=ratio_p * z55,
            z35=ratio_g * z55,
            z45=ratio_g * z55,
            k11=k_b[0],
            k22=k_b[1],
            k33=k_b[2],
            k44=k_b[3],
            w=mesh_frequency / omega_n,
            beta_deg=beta_deg,
            phi_h=phi_h,
            coupling_pinion=ratio_p,
            coupling_gear=ratio_g,
        )


EPS_RANGE = (0.0, 1.0)


def eps_array(eps, name: str = "eps"):
    """``eps`` as a 1-D float array (a scalar gives one value).

    Parameters
    ----------
    eps : float or array_like
    name : str
        The argument's name, for the error message.

    Returns
    -------
    ndarray (n,)

    Raises
    ------
    ValueError
        For anything not numeric, naming ``name``.
    """
    import numpy as np

    try:
        return np.atleast_1d(np.asarray(eps, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or a sequence of numbers; got {eps!r}") from None


def check_eps(eps, name: str = "eps") -> None:
    """Refuse eps values that are not finite or not in ``[0, 1]`` (so ``k55 = 1 - eps cos(w t) >= 0``).

    Parameters
    ----------
    eps : ndarray
    name : str
        The argument's name, for the error message.

    Raises
    ------
    ValueError
        Naming ``name``, the allowed range and the values given.
    """
    import numpy as np

    arr = np.asarray(eps, dtype=float)
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; got {eps!r}")
    lo, hi = EPS_RANGE
    if arr.min() < lo or arr.max() > hi:
        raise ValueError(
            f"{name} must lie in [{lo}, {hi}] (the mesh stiffness 1 - eps cos(w t) must stay >= 0); "
            f"got values in [{arr.min()}, {arr.max()}]"
        )
