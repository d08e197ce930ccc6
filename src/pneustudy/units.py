"""Unit conversion at the edges of the toolbox.

Everything inside :mod:`pneustudy` is SI (m, kg, s, Pa, N). Parameter files, the CLI,
tables and plots may use engineering units (mm, bar, g/s, MPa); they are converted here and
only here.

Pressures carry their reference in the name: ``*_abs`` is absolute, ``*_gauge`` is relative
to the ambient pressure. The paper quotes *absolute* pressures in bar (Section 5.2).
"""

from __future__ import annotations

import math

#: Standard gravity (m/s^2).
G = 9.81
#: Ambient pressure assumed by the study (Pa, absolute); the paper's P0 (Eq 10).
P_ATM = 1.0e5
BAR = 1.0e5

# factor to SI for every unit the parameter files may use, grouped by SI dimension
_FACTORS: dict[str, tuple[str, float]] = {
    "m": ("m", 1.0),
    "mm": ("m", 1e-3),
    "cm": ("m", 1e-2),
    "um": ("m", 1e-6),
    "kg": ("kg", 1.0),
    "g": ("kg", 1e-3),
    "Pa": ("Pa", 1.0),
    "kPa": ("Pa", 1e3),
    "MPa": ("Pa", 1e6),
    "bar": ("Pa", BAR),
    "N": ("N", 1.0),
    "N/m": ("N/m", 1.0),
    "N/mm": ("N/m", 1e3),
    "kN/m": ("N/m", 1e3),
    "N*s^a/m": ("N*s^a/m", 1.0),
    "N*s/m": ("N*s/m", 1.0),
    "s": ("s", 1.0),
    "ms": ("s", 1e-3),
    "Hz": ("Hz", 1.0),
    "rad/s": ("rad/s", 1.0),
    "m/s": ("m/s", 1.0),
    "mm/s": ("m/s", 1e-3),
    "m^3": ("m^3", 1.0),
    "kg/s": ("kg/s", 1.0),
    "g/s": ("kg/s", 1e-3),
    "-": ("-", 1.0),
    "%": ("-", 1e-2),
}

FREQ_UNITS = {"Hz": 1.0, "rad/s": 1.0 / (2.0 * math.pi), "kHz": 1e3}


def si_unit(unit: str) -> str:
    """Return the SI unit that ``unit`` converts to; raise ``ValueError`` if unknown.

    Parameters
    ----------
    unit : str
        A unit the parameter files may use, e.g. ``"mm"``, ``"bar"``, ``"N/mm"``.
    """
    try:
        return _FACTORS[unit][0]
    except KeyError:
        raise ValueError(
            f"unit: unknown unit {unit!r}; allowed: {', '.join(sorted(_FACTORS))}"
        ) from None


def check_unit(unit: object, expected_si: str, where: str) -> str:
    """Refuse a ``unit`` that is unknown or not a unit of ``expected_si``; return it.

    Parameters
    ----------
    unit : object
        The unit a file gave (should be a string such as ``"mm"``).
    expected_si : str
        The SI unit of the quantity, e.g. ``"m"``.
    where : str
        What starts the message, e.g. ``"parameter 'rubber.b'"``.

    Examples
    --------
    >>> check_unit("mm", "m", "geometry.D1")
    'mm'
    """
    if not isinstance(unit, str) or unit not in _FACTORS:
        raise ValueError(f"{where}: unknown unit {unit!r}; expected a unit of {expected_si}")
    if _FACTORS[unit][0] != expected_si:
        raise ValueError(f"{where}: unit {unit!r} is not a unit of {expected_si}")
    return unit


def to_si(value: float, unit: str) -> float:
    """Convert ``value`` given in ``unit`` to SI.

    Parameters
    ----------
    value : float
        The number as given.
    unit : str
        Its unit (see :func:`si_unit`); ``ValueError`` if unknown.

    Examples
    --------
    >>> to_si(23, "mm")
    0.023
    >>> to_si(1.2, "bar")
    120000.0
    """
    si_unit(unit)
    return float(value) * _FACTORS[unit][1]


def from_si(value: float, unit: str) -> float:
    """Convert an SI ``value`` to ``unit`` (inverse of :func:`to_si`).

    Parameters
    ----------
    value, unit : float, str
        The number in SI and the target unit, as in :func:`to_si`.
    """
    si_unit(unit)
    return float(value) / _FACTORS[unit][1]


def hz_from(value: float, unit: str = "Hz") -> float:
    """Convert a frequency in ``unit`` (``Hz``, ``kHz`` or ``rad/s``) to Hz.

    Parameters
    ----------
    value : float
        The frequency as given.
    unit : {'Hz', 'kHz', 'rad/s'}
        Its unit; ``ValueError`` if another.
    """
    try:
        return float(value) * FREQ_UNITS[unit]
    except KeyError:
        raise ValueError(
            f"freq unit: unknown frequency unit {unit!r}; allowed: {', '.join(FREQ_UNITS)}"
        ) from None


def bar_abs_to_pa(p_bar_abs: float) -> float:
    """Absolute pressure in bar to Pa (absolute).

    Parameters
    ----------
    p_bar_abs : float
        Absolute pressure (bar).
    """
    return float(p_bar_abs) * BAR


def pa_to_bar(p_pa: float) -> float:
    """Pressure in Pa to bar (same reference).

    Parameters
    ----------
    p_pa : float
        Pressure (Pa), absolute or gauge.
    """
    return float(p_pa) / BAR


_SUP = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def _check_sig(sig: int) -> None:
    """Refuse a number of significant figures outside 1 to 15."""
    if not 1 <= int(sig) <= 15:
        raise ValueError(f"sig: {sig!r} is outside the allowed range 1 to 15")


def fmt_sig(value: float, unit: str = "", sig: int = 3) -> str:
    """``value`` with ``sig`` significant figures and its unit: the one number formatter of the book.

    A value that is not zero never prints as ``0``, ``0.0`` or ``0.00``: 0.0004 gives ``0.0004``,
    3e-7 gives ``3×10⁻⁷``; values of ``10**sig`` and more print whole (``12345``). Zero prints
    ``0``; NaN and None print ``n/a``. The unit follows after a space (``%`` too: ``5.9 %``);
    ``""`` or ``"-"`` prints none.

    Parameters
    ----------
    value : float
        The number.
    unit : str
        Its unit, as written after the number.
    sig : int
        Significant figures (1 to 15).

    Returns
    -------
    str

    Raises
    ------
    ValueError
        When ``sig`` is outside 1 to 15.
    """
    _check_sig(sig)
    sig = int(sig)
    suffix = "" if unit in ("", "-", None) else f" {unit}"
    if value is None or not math.isfinite(float(value)):
        return "n/a" if value is None or math.isnan(float(value)) else f"{'-' if float(value) < 0 else ''}inf{suffix}"
    v = float(value)
    if v == 0.0:
        return f"0{suffix}"
    exp = math.floor(math.log10(abs(v)))
    mant = round(v / 10.0 ** exp, sig - 1)
    if abs(mant) >= 10.0:  # 9.995 -> 10.0
        exp += 1
    if exp >= sig:
        text = f"{v:.0f}"
    elif exp < -4:
        m = f"{v / 10.0 ** exp:.{sig - 1}f}".rstrip("0").rstrip(".")
        text = f"{m}\u00d710{str(exp).translate(_SUP)}"
    else:
        text = f"{v:.{max(0, sig - 1 - exp)}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
    return text + suffix


def round_sig(values, sig: int = 3):
    """``values`` (a number, array, Series or DataFrame) rounded to ``sig`` significant figures.

    Unlike ``round(n)``, a small value that is not zero keeps its leading digits (``0.0004`` stays
    ``0.0004``, not ``0.0``); non-numeric columns of a DataFrame are returned unchanged.

    Parameters
    ----------
    values : float, array_like, pandas.Series or pandas.DataFrame
        The numbers.
    sig : int
        Significant figures (1 to 15).

    Returns
    -------
    Same type as ``values``; a ``sig`` outside 1 to 15 raises ``ValueError`` as in :func:`fmt_sig`.
    """
    import numpy as np

    _check_sig(sig)

    def one(a):
        a = np.asarray(a, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            mag = np.where((a == 0) | ~np.isfinite(a), 0, np.floor(np.log10(np.abs(np.where(a == 0, 1, a)))))
            scale = 10.0 ** (int(sig) - 1 - mag)
            return np.where(np.isfinite(a) & (a != 0), np.round(a * scale) / scale, a)

    if hasattr(values, "select_dtypes"):  # DataFrame
        out = values.copy()
        for c in out.columns:
            kind = getattr(out[c].dtype, "kind", "O")
            if kind == "f":
                out[c] = one(out[c].to_numpy())
        return out
    if hasattr(values, "to_numpy"):  # Series
        return values.copy().__class__(one(values.to_numpy()), index=values.index, name=values.name)
    r = one(values)
    return float(r) if r.ndim == 0 else r
