"""The book's offline explorer: the linear transmissibility precomputed on a grid of sliders.

A book page cannot run Python, so :func:`explorer_data` evaluates
:func:`pneustudy.linear.transmissibility` (the exact fractional frequency response, with the
payload mount of a set that has one) at every combination of the sliders and packs the curves
into a compact JSON document; :func:`explorer_html` returns the page's HTML: one ``<input
type="range">`` per parameter and a plotly figure (built with the ``plotly`` package, drawn by
the ``plotly.min.js`` that the book bundles in its ``_static`` folder, no CDN) that redraws
the curve when a slider moves, with the paper's Table 2 points beside it.

Sliders (:func:`slider_axes`)
    payload and absolute pressure on the grid of simulation 3 (``sim3.mass_*``,
    ``sim3.pressure_*`` in ``data/paper``); the rubber order ``a`` at the set's value and
    +/- 0.15, 0.3; the coefficient ``b`` at 1/4-4 times the set's; the connector ratio eps2
    at the set's and +/- 0.2; and, while the set has a payload mount, its stiffness at 0
    (rigid), 1/4, 1 and 4 times the set's.

Encoding
    ``log10 T`` (``T`` as a ratio) quantised to ``uint16`` codes 1-65535 over
    ``[LOG_MIN, LOG_MAX]`` (resolution 1.1e-4 decades, 0.03 %), little-endian, base64; code 0
    means "no value" (NaN); the array is C-ordered over the sliders in :func:`slider_axes`
    order, then frequency.

Uncertainty bands
    ``explorer_data(..., band=f)`` with ``f(p, freq_hz) -> (T_low, T_high)`` (ratios), or
    ``None`` where there is no band, is evaluated at every grid point like the curve and
    stored under ``"band"`` for the points that have one (``index``: their flat grid indices,
    ``low``/``high``: their curves, encoded as above); the page draws it as a shaded area
    around the curve where it exists. :func:`calibration_band` is the band the book draws: the 95 % band of the
    set's calibration (:func:`pneustudy.uncertainty.band`), only where every fitted
    parameter is at its calibrated value.

Family members
    :func:`family_explorer_html` puts one explorer per member of a family of sets (for example
    ``params.load_family("experiment")``) on the page behind a member selector: each member
    keeps its own sliders (a member with a payload mount has the mount slider), its own curve
    and band; the selector shows one member at a time.
"""

from __future__ import annotations

import base64
import html as _html
import json
import math
from typing import Any, Callable, Mapping

import numpy as np

from .. import linear, paperdata
from ..params import ParameterSet

__all__ = ["LOG_MIN", "LOG_MAX", "FREQ_HZ", "slider_axes", "explorer_data", "calibration_band", "encode",
           "decode", "figure", "explorer_html", "family_explorer_html", "PLOTLY_JS"]

#: Range of the quantised ``log10 T``.
LOG_MIN, LOG_MAX = -4.0, 3.5   # up to T = 3162 (a lightly damped resonance)
#: Frequencies of the curves (Hz): 1-200 Hz log-spaced, 72 points a decade between 8 and 80 Hz
#: (where the payload mount's notch and hump move with the sliders), 24 a decade elsewhere.
FREQ_HZ = np.unique(np.round(np.concatenate([np.geomspace(1.0, 8.0, 23), np.geomspace(8.0, 80.0, 73),
                                             np.geomspace(80.0, 200.0, 11)]), 6))
#: Where the page loads plotly from (relative to a top-level page of the book).
PLOTLY_JS = "_static/plotly.min.js"


def slider_axes(pset: ParameterSet) -> list[dict[str, Any]]:
    """The sliders: key, label, unit, values (SI) and display values, and the set's own index.

    Parameters
    ----------
    pset : ParameterSet
        The centre of the grid (on the book's page, the default set and the other members of the family ``experiment``).

    Returns
    -------
    list of dict
        ``{"key", "label", "unit", "values", "shown", "start"}`` per slider; ``key`` is a
        :meth:`~pneustudy.params.ParameterSet.with_values` key, ``values`` in SI, ``shown``
        in the unit of ``unit`` (kg, bar, -, N s^a/m, kN/m), ``start`` the index the page
        opens at.
    """
    def grid(prefix: str) -> np.ndarray:
        a, b, s = (float(paperdata.quoted_row(f"{prefix}_{x}")["value"]) for x in ("start", "stop", "step"))
        return np.round(np.arange(a, b + s / 2, s), 6)

    def nearest(vals, v) -> int:
        return int(np.argmin(np.abs(np.asarray(vals, float) - v)))

    masses = grid("sim3.mass")
    pressures = grid("sim3.pressure")
    a0, b0, e0 = pset.rubber.alpha, pset.rubber.b, pset.geometry.eps2
    alphas = np.clip(a0 + np.array([-0.3, -0.15, 0.0, 0.15, 0.3]), 0.05, 1.95)
    bs = b0 * np.array([0.25, 0.5, 1.0, 2.0, 4.0])
    eps = np.clip(e0 + np.array([-0.2, 0.0, 0.2]), 0.05, 0.95)
    axes = [
        {"key": "rig.payload", "label": "payload", "unit": "kg", "values": masses, "shown": masses,
         "start": nearest(masses, pset.rig.payload)},
        {"key": "gas.pressure_abs", "label": "pressure (absolute)", "unit": "bar", "values": pressures * 1e5,
         "shown": pressures, "start": nearest(pressures, pset.gas.pressure_abs / 1e5)},
        {"key": "rubber.alpha", "label": "rubber order a", "unit": "-", "values": alphas, "shown": alphas,
         "start": 2},
        {"key": "rubber.b", "label": "rubber coefficient b", "unit": "N s^a/m", "values": bs, "shown": bs,
         "start": 2},
        {"key": "geometry.eps2", "label": "connector ratio eps2", "unit": "-", "values": eps, "shown": eps,
         "start": 1},
    ]
    kc = pset.rig.mount_stiffness
    if kc > 0:
        ks = kc * np.array([0.0, 0.25, 1.0, 4.0])
        axes.append({"key": "rig.mount_stiffness", "label": "payload mount stiffness (0 = rigid)", "unit": "kN/m",
                     "values": ks, "shown": ks / 1e3, "start": 2})
    return axes


def encode(T: np.ndarray) -> str:
    """``T`` (ratios) as base64 of little-endian ``uint16`` quantised ``log10 T`` (see module docstring).

    Parameters
    ----------
    T : array_like
        Positive transmissibilities (ratio).
    """
    T = np.asarray(T, float)
    lg = np.log10(np.clip(np.where(np.isfinite(T), T, 1.0), 10**LOG_MIN, 10**LOG_MAX))
    q = np.clip(np.round((lg - LOG_MIN) / (LOG_MAX - LOG_MIN) * 65535), 1, 65535)
    q = np.where(np.isfinite(T), q, 0).astype("<u2")               # 0: no value
    return base64.b64encode(q.tobytes()).decode("ascii")


def decode(s: str, shape: tuple[int, ...]) -> np.ndarray:
    """Inverse of :func:`encode` (what the page's JavaScript does), as ratios.

    Parameters
    ----------
    s : str
        Base64 text.
    shape : tuple of int
        Grid shape (sliders, then frequency).
    """
    q = np.frombuffer(base64.b64decode(s), dtype="<u2").astype(float)
    T = 10 ** (LOG_MIN + q / 65535 * (LOG_MAX - LOG_MIN))
    return np.where(q == 0, np.nan, T).reshape(shape)


def explorer_data(pset: ParameterSet, *, freq_hz: np.ndarray | None = None,
                  band: Callable[[ParameterSet, np.ndarray], tuple[np.ndarray, np.ndarray] | None] | None = None,
                  band_label: str = "uncertainty band",
                  progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Precompute every curve of the explorer with :func:`pneustudy.linear.transmissibility`.

    Parameters
    ----------
    pset : ParameterSet
        Centre of the grid (its rubber, eps2 and mount; payload and pressure run over the grid).
    freq_hz : array_like, optional
        Frequencies (Hz); default :data:`FREQ_HZ`.
    band : callable, optional
        ``band(p, freq_hz) -> (T_low, T_high)`` (ratios) at one grid point, or ``None`` for
        no band there; stored under ``"band"`` and drawn as a shaded area (for example
        :func:`calibration_band`).
    band_label : str
        The band's name in the legend.
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    dict
        JSON-serialisable: ``freq_hz``, ``sliders`` (:func:`slider_axes` with lists),
        ``shape``, ``T`` (:func:`encode`), optionally ``band`` (``{"index", "low", "high"}``:
        the flat grid indices that have a band and their edges) and ``band_label``, ``table2``
        (the paper's rows: ``freq_hz, mass_kg, pressure_bar, sim_pct, exp_pct``), ``log_range``,
        ``set`` (the set's name).
    """
    f = FREQ_HZ if freq_hz is None else np.asarray(freq_hz, float)
    axes = slider_axes(pset)
    shape = tuple(len(a["values"]) for a in axes) + (len(f),)
    T = np.empty(shape)
    b_index, lo, hi = [], [], []
    total = int(np.prod(shape[:-1]))
    for n, idx in enumerate(np.ndindex(*shape[:-1])):
        p = pset.with_values({a["key"]: float(a["values"][i]) for a, i in zip(axes, idx)}, note="explorer grid")
        T[idx] = linear.transmissibility(p, f)
        if band:
            b = band(p, f)
            if b is not None:
                b_index.append(n)
                lo.append(np.asarray(b[0], float))
                hi.append(np.asarray(b[1], float))
        if progress:
            progress(n + 1, total)
    t2 = paperdata.table2()
    out: dict[str, Any] = {
        "set": pset.name,
        "freq_hz": [round(float(x), 5) for x in f],
        "sliders": [{**a, "values": [float(v) for v in a["values"]], "shown": [float(v) for v in a["shown"]]}
                    for a in axes],
        "shape": list(shape),
        "log_range": [LOG_MIN, LOG_MAX],
        "T": encode(T),
        "table2": {c: [float(v) for v in t2[c]] for c in ("freq_hz", "mass_kg", "pressure_bar", "sim_pct", "exp_pct")},
    }
    if band:
        out["band"] = {"index": b_index, "low": encode(np.array(lo).reshape(-1)),
                       "high": encode(np.array(hi).reshape(-1))}
        out["band_label"] = band_label
    return out


def calibration_band(pset: ParameterSet, level: float = 0.95
                     ) -> Callable[[ParameterSet, np.ndarray], tuple[np.ndarray, np.ndarray] | None]:
    """The explorer's band: the ``level`` band of ``pset``'s calibration, where it applies.

    The band of :func:`pneustudy.uncertainty.band` (the calibration's Jacobian covariance,
    propagated to ``ln T`` by the delta method) at the grid point, for the points where every
    parameter the calibration fitted is at ``pset``'s value, so that the curve is the
    calibrated model at another payload, pressure or connector ratio. Where a slider has moved
    a fitted parameter (the rubber's ``a``, ``b`` or the mount) the curve is no longer the
    calibrated model, and the callable returns ``None`` (no band).

    Parameters
    ----------
    pset : ParameterSet
        A calibrated set (its ``[meta]`` keeps the fit record, :func:`pneustudy.uncertainty.calibration`).
    level : float
        Two-sided coverage, in (0, 1).

    Returns
    -------
    callable
        ``f(p, freq_hz) -> (T_low, T_high) | None``, for :func:`explorer_data`'s ``band``.

    Raises
    ------
    ValueError
        ``pset`` has no calibration record, or ``level`` is outside (0, 1).
    """
    from .. import uncertainty
    from .._validate import check_range

    check_range("level", level, 0, 1, lo_open=True, hi_open=True)
    cal = uncertainty.calibration(pset)
    fitted = {k: pset.get(k) for k in cal.rig_keys}   # fitted fields (and b's tie, if any)

    def band(p: ParameterSet, freq_hz: np.ndarray):
        if any(not math.isclose(p.get(k), v, rel_tol=1e-9, abs_tol=1e-12) for k, v in fitted.items()):
            return None
        lo, _, hi = uncertainty.band(p, freq_hz, level, cal=cal)
        return lo, hi

    return band


def figure(data: dict[str, Any]) -> Any:
    """The plotly figure the page starts from (the set's own curve, Table 2 points, the 100 % line).

    Traces, in order: 0 the band's lower edge and 1 its upper edge (empty without a band),
    2 the curve, 3 the set's own curve (dashed, the reference), 4 the Table 2 experimental
    points at the sliders' payload and pressure, 5 the paper's simulated points there,
    6 every other Table 2 point (faded).

    Parameters
    ----------
    data : dict
        :func:`explorer_data` output.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go

    sl = data["sliders"]
    start = tuple(a["start"] for a in sl)
    T = decode(data["T"], tuple(data["shape"]))
    f = data["freq_hz"]
    y0 = (100 * T[start]).tolist()
    m0 = sl[0]["shown"][start[0]]
    p0 = sl[1]["shown"][start[1]]
    t2 = data["table2"]
    here = [i for i in range(len(t2["freq_hz"]))
            if abs(t2["mass_kg"][i] - m0) < 1e-9 and abs(t2["pressure_bar"][i] - p0) < 1e-9]
    other = [i for i in range(len(t2["freq_hz"])) if i not in here]
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=[], y=[], mode="lines", line={"width": 0}, hoverinfo="skip", showlegend=False))
    fig.add_trace(go.Scatter(x=[], y=[], mode="lines", line={"width": 0}, fill="tonexty",
                             fillcolor="rgba(31,119,180,0.18)", name=data.get("band_label", "uncertainty band"),
                             hoverinfo="skip", showlegend="band" in data))
    fig.add_trace(go.Scatter(x=f, y=y0, mode="lines", name="linear model, sliders", line={"color": "#1f77b4", "width": 2.5},
                             hovertemplate="%{x:.1f} Hz: T = %{y:.1f} %<extra></extra>"))
    fig.add_trace(go.Scatter(x=f, y=y0, mode="lines", name=f"set '{data['set']}' (start)",
                             line={"color": "#7f7f7f", "width": 1.2, "dash": "dash"}, hoverinfo="skip"))
    fig.add_trace(go.Scatter(x=[t2["freq_hz"][i] for i in here], y=[t2["exp_pct"][i] for i in here],
                             mode="markers", name="Table 2, experiment (this payload and pressure)",
                             marker={"color": "#d62728", "size": 10, "symbol": "circle"},
                             hovertemplate="experiment %{x:g} Hz: %{y:.1f} %<extra></extra>"))
    fig.add_trace(go.Scatter(x=[t2["freq_hz"][i] for i in here], y=[t2["sim_pct"][i] for i in here],
                             mode="markers", name="Table 2, paper's simulation (this payload and pressure)",
                             marker={"color": "#d62728", "size": 10, "symbol": "circle-open", "line": {"width": 2}},
                             hovertemplate="paper's simulation %{x:g} Hz: %{y:.1f} %<extra></extra>"))
    fig.add_trace(go.Scatter(x=[t2["freq_hz"][i] for i in other], y=[t2["exp_pct"][i] for i in other],
                             mode="markers", name="Table 2, experiment (other payload or pressure)",
                             marker={"color": "rgba(120,120,120,0.45)", "size": 7},
                             hovertemplate="experiment %{x:g} Hz: %{y:.1f} %<extra></extra>"))
    fig.add_hline(y=100, line={"color": "#999", "width": 1})
    # the y axis holds every curve the sliders can show and every Table 2 point (a fixed 1-1000 %
    # axis hid a model that transmits less than 1 % at 100 Hz)
    finite = 100 * T[np.isfinite(T) & (T > 0)]
    pts = [v for v in list(t2["exp_pct"]) + list(t2["sim_pct"]) if v and v > 0]
    y_lo = math.floor(math.log10(max(min([float(finite.min())] + pts), 10 ** (LOG_MIN + 2))))
    y_hi = math.ceil(math.log10(min(max([float(finite.max())] + pts), 10 ** (LOG_MAX + 2))))
    ticks = [m * 10.0 ** e for e in range(y_lo, y_hi + 1) for m in (1, 2, 5) if y_lo <= math.log10(m) + e <= y_hi]
    fig.update_layout(
        xaxis={"type": "log", "title": {"text": "excitation frequency (Hz)"}, "range": [0, math.log10(200)],
               "tickvals": [1, 2, 5, 10, 20, 50, 100, 200]},
        yaxis={"type": "log", "title": {"text": "transmissibility T (%)"}, "range": [y_lo, y_hi],
               "tickvals": ticks, "ticktext": [f"{v:g}" for v in ticks]},
        margin={"l": 70, "r": 20, "t": 30, "b": 60}, height=480, template="plotly_white",
        legend={"x": 0.99, "y": 0.99, "xanchor": "right", "font": {"size": 11}, "bgcolor": "rgba(255,255,255,0.8)"},
    )
    return fig


_JS = r"""
(function () {
  var D = %(data)s, FIG = %(fig)s, root = document.getElementById("%(id)s");
  var plot = root.querySelector(".pneu-explorer-plot"), out = root.querySelector(".pneu-explorer-readout");
  function dec(s) {
    var b = atob(s), n = b.length / 2, a = new Float32Array(n), lo = D.log_range[0], hi = D.log_range[1];
    for (var i = 0; i < n; i++) {
      var q = b.charCodeAt(2 * i) | (b.charCodeAt(2 * i + 1) << 8);
      a[i] = q === 0 ? NaN : 100 * Math.pow(10, lo + q / 65535 * (hi - lo));  // 0: no value
    }
    return a;
  }
  var T = dec(D.T), LO = D.band ? dec(D.band.low) : null, HI = D.band ? dec(D.band.high) : null;
  var nf = D.freq_hz.length, inputs = root.querySelectorAll("input[type=range]"), BI = {};
  if (D.band) D.band.index.forEach(function (g, r) { BI[g] = r; });   // grid index -> band row
  function idx() { var k = 0; for (var j = 0; j < inputs.length; j++) k = k * D.shape[j] + (+inputs[j].value); return k; }
  function curve(a, row) { var k = (row === undefined ? idx() : row) * nf; return Array.prototype.slice.call(a, k, k + nf); }
  function fmt(v) { return Math.abs(v) >= 100 ? v.toFixed(0) : (Math.abs(v) >= 1 ? v.toFixed(1) : String(+v.toPrecision(2))); }
  function at(y, f) {  // T at f (Hz), log-interpolated
    for (var i = 1; i < nf; i++) if (D.freq_hz[i] >= f) {
      var w = Math.log(f / D.freq_hz[i - 1]) / Math.log(D.freq_hz[i] / D.freq_hz[i - 1]);
      return Math.exp((1 - w) * Math.log(y[i - 1]) + w * Math.log(y[i]));
    }
    return y[nf - 1];
  }
  function update() {
    for (var j = 0; j < inputs.length; j++) {
      var s = D.sliders[j]; root.querySelector("#%(id)s-v" + j).textContent = fmt(s.shown[+inputs[j].value]) + (s.unit === "-" ? "" : " " + s.unit);
    }
    var y = curve(T), m = D.sliders[0].shown[+inputs[0].value], p = D.sliders[1].shown[+inputs[1].value];
    var t2 = D.table2, hx = [], he = [], hs = [], ox = [], oe = [];
    for (var i = 0; i < t2.freq_hz.length; i++) {
      if (Math.abs(t2.mass_kg[i] - m) < 1e-9 && Math.abs(t2.pressure_bar[i] - p) < 1e-9) { hx.push(t2.freq_hz[i]); he.push(t2.exp_pct[i]); hs.push(t2.sim_pct[i]); }
      else { ox.push(t2.freq_hz[i]); oe.push(t2.exp_pct[i]); }
    }
    var row = BI[idx()], lo = [], hi = [];
    if (LO && row !== undefined) { lo = curve(LO, row); hi = curve(HI, row); }   // else no band here
    var fx = lo.length ? D.freq_hz : [];
    Plotly.restyle(plot, {x: [fx, fx, D.freq_hz, hx, hx, ox], y: [lo, hi, y, he, hs, oe]}, [0, 1, 2, 4, 5, 6]);
    var txt = "T(40 Hz) = " + fmt(at(y, 40)) + " %%, T(100 Hz) = " + fmt(at(y, 100)) + " %%";
    if (lo.length) txt += " (band " + fmt(at(lo, 40)) + "-" + fmt(at(hi, 40)) + " %% and " + fmt(at(lo, 100)) + "-" + fmt(at(hi, 100)) + " %%)";
    else if (LO) txt += " (no band: a fitted parameter moved)";
    if (hx.length) txt += "; Table 2 at " + m + " kg, " + p + " bar: " + hx.map(function (f, i) { return f + " Hz " + he[i] + " %%"; }).join(", ");
    out.textContent = txt;
    root.setAttribute("data-index", idx());
  }
  Plotly.newPlot(plot, FIG.data, FIG.layout, {responsive: true, displaylogo: false}).then(function () {
    for (var j = 0; j < inputs.length; j++) inputs[j].addEventListener("input", update);
    update();
    root.setAttribute("data-drawn", "1");
    if (location.hash === "#selftest") {  // the browser check: move every slider, the curve must change
      var ok = true;
      for (var j = 0; j < inputs.length; j++) {
        var before = JSON.stringify(plot.data[2].y), v0 = inputs[j].value;
        inputs[j].value = (+v0 + 1) %% D.shape[j]; inputs[j].dispatchEvent(new Event("input"));
        if (JSON.stringify(plot.data[2].y) === before) ok = false;
        inputs[j].value = v0; inputs[j].dispatchEvent(new Event("input"));
      }
      root.setAttribute("data-selftest", ok ? "ok" : "failed");
    }
  });
})();
"""


def explorer_html(data: dict[str, Any], *, div_id: str = "pneu-explorer", plotly_src: str = PLOTLY_JS) -> str:
    """The explorer as one HTML fragment: the sliders, the plot, a readout, the script.

    Parameters
    ----------
    data : dict
        :func:`explorer_data` output.
    div_id : str
        Id of the outer ``<div>``; the page sets ``data-drawn="1"`` on it once plotly has drawn,
        and, opened with ``#selftest``, ``data-selftest="ok"`` if every slider changes the curve.
    plotly_src : str
        URL of ``plotly.min.js`` relative to the page (a local file: the book works offline);
        empty: no script tag (the page loads plotly once, as :func:`family_explorer_html` does).

    Returns
    -------
    str
    """
    rows = []
    for j, a in enumerate(data["sliders"]):
        rows.append(
            f'<label style="display:flex;gap:0.6em;align-items:center;margin:0.15em 0">'
            f'<span style="width:17em">{_html.escape(a["label"])}</span>'
            f'<input type="range" min="0" max="{len(a["values"]) - 1}" step="1" value="{a["start"]}" '
            f'aria-label="{_html.escape(a["label"])}" style="flex:1">'
            f'<span id="{div_id}-v{j}" style="width:8em;font-family:monospace"></span></label>')
    fig = figure(data)
    js = _JS % {"data": json.dumps(data, separators=(",", ":")), "fig": fig.to_json(), "id": div_id}
    return (f'<div id="{div_id}" class="pneu-explorer">'
            + (f'<script src="{_html.escape(plotly_src)}"></script>' if plotly_src else "")
            + f'<div class="pneu-explorer-sliders">{"".join(rows)}</div>'
            f'<div class="pneu-explorer-plot" style="width:100%;height:480px"></div>'
            f'<p class="pneu-explorer-readout" style="font-family:monospace;font-size:0.85em"></p>'
            f"<script>{js}</script></div>")


_FAMILY_JS = r"""
(function () {
  var root = document.getElementById("%(id)s"), sel = root.querySelector("select");
  var panes = [].slice.call(root.querySelectorAll(".pneu-family-pane"));
  function show(name) {
    panes.forEach(function (p) {
      var on = p.getAttribute("data-member") === name, plot = p.querySelector(".pneu-explorer-plot");
      p.style.display = on ? "" : "none";
      if (on && window.Plotly && plot && plot.data) Plotly.Plots.resize(plot);
    });
    root.setAttribute("data-member", name);
  }
  sel.addEventListener("change", function () { show(sel.value); });
  var tries = 0;
  (function wait() {  // every member's explorer draws while visible, then one is shown
    var drawn = panes.every(function (p) { return p.querySelector(".pneu-explorer").getAttribute("data-drawn") === "1"; });
    if (!drawn && tries++ < 300) { setTimeout(wait, 50); return; }
    show(sel.value);
    if (location.hash === "#selftest") {  // the browser check: each option shows its member alone
      var ok = drawn, v0 = sel.value;
      [].forEach.call(sel.options, function (o) {
        sel.value = o.value; sel.dispatchEvent(new Event("change"));
        var vis = panes.filter(function (p) { return p.style.display !== "none"; });
        if (vis.length !== 1 || vis[0].getAttribute("data-member") !== o.value) ok = false;
      });
      sel.value = v0; sel.dispatchEvent(new Event("change"));
      root.setAttribute("data-switch", ok ? "ok" : "failed");
    }
  })();
})();
"""


def family_explorer_html(members: Mapping[str, dict[str, Any]], *, start: str | None = None,
                         labels: Mapping[str, str] | None = None, div_id: str = "pneu-family",
                         plotly_src: str = PLOTLY_JS) -> str:
    """One explorer per family member behind a member selector, as one HTML fragment.

    Parameters
    ----------
    members : mapping
        ``{member name: explorer_data(...) output}``, in the selector's order.
    start : str, optional
        The member shown first (default the first).
    labels : mapping, optional
        ``{member name: text of its option}`` (default the member name and its set).
    div_id : str
        Id of the outer ``<div class="pneu-family">``; the members' explorers get
        ``{div_id}-0``, ``{div_id}-1``, ... Opened with ``#selftest``, the page sets
        ``data-switch="ok"`` on it if every option shows its member and only it.
    plotly_src : str
        URL of ``plotly.min.js`` relative to the page, loaded once.

    Returns
    -------
    str
    """
    if not members:
        raise ValueError("members: no members; allowed a non-empty mapping of member name -> explorer data")
    names = list(members)
    start = names[0] if start is None else start
    if start not in members:
        raise ValueError(f"start: {start!r} is not a member; allowed: {', '.join(names)}")
    text = {n: (labels or {}).get(n, f"{n} (set {members[n].get('set', n)})") for n in names}
    opts = "".join(f'<option value="{_html.escape(n)}"{" selected" if n == start else ""}>{_html.escape(text[n])}</option>'
                   for n in names)
    panes = "".join(f'<div class="pneu-family-pane" data-member="{_html.escape(n)}">'
                    f'{explorer_html(members[n], div_id=f"{div_id}-{i}", plotly_src="")}</div>'
                    for i, n in enumerate(names))
    return (f'<div id="{div_id}" class="pneu-family" data-member="{_html.escape(start)}">'
            f'<script src="{_html.escape(plotly_src)}"></script>'
            f'<label style="display:flex;gap:0.6em;align-items:center;margin:0.3em 0">'
            f'<span style="width:17em">family member</span>'
            f'<select aria-label="family member">{opts}</select></label>'
            f"{panes}<script>{_FAMILY_JS % {'id': div_id}}</script></div>")
