"""The five validated sections of a parameter set (Table 1, Eq 1-25)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .. import units
from .._validate import check_range
from . import SPECS



class _Section:
    """Mixin: range-check every field against :data:`SPECS` after construction."""

    _section: str = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            spec = SPECS[self._section][f.name]
            value = check_range(f"{self._section}.{f.name}", getattr(self, f.name), spec.lo, spec.hi,
                                lo_open=spec.lo_open, hi_open=spec.hi_open,
                                unit="" if spec.unit == "-" else spec.unit)
            object.__setattr__(self, f.name, value)
        self._check_consistency()

    def _check_consistency(self) -> None:  # pragma: no cover - overridden
        pass


@dataclass(frozen=True)
class Geometry(_Section):
    """Chamber and connector geometry (Table 1, Eq 1-7), in metres.

    Attributes
    ----------
    L1 : float
        Step length of the air chamber (m).
    L2 : float
        Length of the air spring cavity (m); the equilibrium floating height.
    D1 : float
        Outer diameter of the rubber connector (m).
    D2 : float
        Inner diameter of the fixed bogie (m), at least ``D1`` (the connector fits its bore).
    eps2 : float
        ``d_m / D1``, inner/outer connector diameter ratio, in (0, 1).
    lm : float
        Floating displacement inside the chamber (m), in [0, L1].
    """

    L1: float = 0.023
    L2: float = 0.056
    D1: float = 0.080
    D2: float = 0.086
    eps2: float = 0.5
    lm: float = 0.0
    _section = "geometry"

    def _check_consistency(self) -> None:
        # what the chamber of Eq 1-7 can be built with (the ranges of SPECS hold already):
        # the connector (outer diameter D1) sits inside the bogie's bore (D2), and the floating
        # part travels inside the step L1; d_m = eps2 D1 < D1 and V_con > 0 then follow.
        if self.D2 < self.D1:
            raise ValueError(f"geometry.D2: {self.D2 * 1e3:g} mm is below D1 = {self.D1 * 1e3:g} mm (a connector "
                             f"wider than the bogie bore); allowed [D1, 1000] mm = [{self.D1 * 1e3:g}, 1000] mm")
        if self.lm > self.L1:
            raise ValueError(f"geometry.lm: {self.lm * 1e3:g} mm exceeds L1 = {self.L1 * 1e3:g} mm; "
                             f"allowed [0, L1] = [0, {self.L1 * 1e3:g}] mm")

    @property
    def dm(self) -> float:
        """Inner connector diameter d_m = eps2 * D1 (m)."""
        return self.eps2 * self.D1

    @property
    def A_ef(self) -> float:
        """Effective area pi D1^2 / 4 (m^2), Eq 10."""
        return math.pi * self.D1**2 / 4.0

    @property
    def eps1(self) -> float:
        """D1 / D2 (Eq 7)."""
        return self.D1 / self.D2

    @property
    def eps3(self) -> float:
        """L1 / L2 (Eq 7)."""
        return self.L1 / self.L2

    @property
    def eps4(self) -> float:
        """lm / L1 (Eq 7)."""
        return self.lm / self.L1


@dataclass(frozen=True)
class Gas(_Section):
    """Polytropic gas (Eq 2, 8-11). Pressures in Pa, absolute.

    Attributes
    ----------
    polytropic_index : float
        Polytropic index lambda, in [1, 1.67] (1 isothermal, 1.4 adiabatic air).
    pressure_abs : float
        Chamber pressure at equilibrium (Pa, absolute), above ambient.
    p_atm : float
        Ambient pressure P0 (Pa, absolute).
    """

    polytropic_index: float = 1.4
    pressure_abs: float = 1.2e5
    p_atm: float = units.P_ATM
    _section = "gas"

    @property
    def pressure_gauge(self) -> float:
        """Chamber pressure above ambient (Pa)."""
        return self.pressure_abs - self.p_atm


@dataclass(frozen=True)
class Rubber(_Section):
    """Fractional Kelvin-Voigt rubber connector (Eq 12-17, 21).

    Attributes
    ----------
    E : float
        Young's modulus of the rubber (Pa).
    thickness : float
        Rubber wall thickness delta (m).
    alpha : float
        Fractional order a of the Kelvin-Voigt element, in (0, 2).
    b : float
        Fractional damping coefficient b (N s^a / m).
    h0 : float
        Activation length of the rubber elastic stiffness (m).
    """

    E: float = 2.0e6
    thickness: float = 2.0e-3
    alpha: float = 0.5
    b: float = 0.0
    h0: float = 0.0
    _section = "rubber"


@dataclass(frozen=True)
class Rig(_Section):
    """Test-rig quantities (Eq 18-25).

    Attributes
    ----------
    payload : float
        Payload mass m0 on the platform (kg).
    platform_mass : float
        Moving mass of the platform itself (kg).
    friction : float
        Friction coefficient f of one linear bearing (Eq 19).
    support_stiffness : float
        Stiffness of a parallel path between bogie and platform (N/m).
    n_springs : float
        Number of pneumatic springs in parallel, 1 or 2.
    mount_stiffness : float
        Stiffness ``k_c`` of a compliant mount between the payload and the platform (N/m).
        0 (the default) means a rigid mount: the payload moves with the platform and the rig
        is the one-mass model of the paper (moving mass ``payload + platform_mass``). With
        ``k_c > 0`` the payload is a second mass on the mount, the platform (mass
        ``platform_mass``, carrying the sensor) rides on the spring.
    mount_damping_ratio : float
        Damping ratio ``zeta_c`` of the payload on its mount, in [0, 2]; the mount's viscous
        coefficient is ``c_c = 2 zeta_c sqrt(k_c m0)`` (N s/m) with the payload ``m0``.
        Ignored for a rigid mount.
    """

    payload: float = 10.0
    platform_mass: float = 0.0
    friction: float = 0.0
    support_stiffness: float = 0.0
    n_springs: float = 1
    mount_stiffness: float = 0.0
    mount_damping_ratio: float = 0.0
    _section = "rig"

    def _check_consistency(self) -> None:
        if self.n_springs not in (1.0, 2.0):
            raise ValueError(f"rig.n_springs: {self.n_springs:g} is not allowed; allowed 1 or 2")
        if self.payload + self.platform_mass <= 0:
            raise ValueError("rig.payload: moving mass payload + platform_mass must be > 0; allowed (0, 2000] kg")

    @property
    def moving_mass(self) -> float:
        """Mass carried by the spring, payload + platform (kg)."""
        return self.payload + self.platform_mass

    @property
    def has_mount(self) -> bool:
        """Whether the payload is a second mass on a compliant mount (``mount_stiffness > 0``
        and a payload > 0); False means the one-mass model."""
        return self.mount_stiffness > 0 and self.payload > 0

    @property
    def mount_damping(self) -> float:
        """Viscous coefficient of the mount ``c_c = 2 zeta_c sqrt(k_c m0)`` (N s/m); 0 if rigid."""
        if not self.has_mount:
            return 0.0
        return 2.0 * self.mount_damping_ratio * math.sqrt(self.mount_stiffness * self.payload)


@dataclass(frozen=True)
class Excitation(_Section):
    """Sinusoidal bogie motion, by displacement amplitude or by peak velocity.

    Exactly one of ``amplitude`` and ``peak_velocity`` is positive.

    Attributes
    ----------
    frequency : float
        Excitation frequency (Hz).
    amplitude : float
        Displacement amplitude of the bogie (m); 0 to use ``peak_velocity``.
    peak_velocity : float
        Peak bogie velocity (m/s); 0 to use ``amplitude``.
    """

    frequency: float = 20.0
    amplitude: float = 5e-3
    peak_velocity: float = 0.0
    _section = "excitation"

    def _check_consistency(self) -> None:
        if (self.amplitude > 0) == (self.peak_velocity > 0):
            raise ValueError(
                "excitation.amplitude: give exactly one of amplitude > 0 or peak_velocity > 0 "
                f"(got amplitude={self.amplitude:g} m, peak_velocity={self.peak_velocity:g} m/s)"
            )

    def amplitude_at(self, frequency_hz: float) -> float:
        """Displacement amplitude (m) at ``frequency_hz``: fixed, or peak_velocity / omega.

        Parameters
        ----------
        frequency_hz : float
            Excitation frequency (Hz).
        """
        if self.amplitude > 0:
            return self.amplitude
        return self.peak_velocity / (2.0 * math.pi * frequency_hz)


SECTION_CLASSES: dict[str, type] = {
    "geometry": Geometry,
    "gas": Gas,
    "rubber": Rubber,
    "rig": Rig,
    "excitation": Excitation,
}
