"""How the report and the console summary name figures and the extension's parameters (text only)."""

from __future__ import annotations

import math

from scenarios.experiments.radar_vision.config import GP_CUES


def pct(x) -> str:
    """A fraction as a percentage, "n/a" for ``None``."""
    return "n/a" if x is None else f"{100 * x:.1f} %"


def interval_of(block: dict, method: str, kind: str = "envelope"):
    """``[low, high]`` of ``method``'s accuracy in ``block["accuracy_interval"]``: ``kind`` "wilson",
    "cluster_bootstrap" or "envelope" -- the wider of the two at each end (a cluster bootstrap over clusters that
    are all right is degenerate at 100 %, a Wilson interval ignores the clusters' correlation; the envelope
    is honest in both cases). ``None`` when absent."""
    iv = (block.get("accuracy_interval") or {}).get(method) or {}
    if kind != "envelope":
        return iv.get(kind)
    ivs = [x for x in (iv.get("wilson"), iv.get("cluster_bootstrap")) if x]
    return [min(x[0] for x in ivs), max(x[1] for x in ivs)] if ivs else None


def pct_iv(block: dict, method: str, kind: str = "envelope") -> str:
    """``block``'s accuracy of ``method`` as a percentage with its 95 % interval (:func:`interval_of`), e.g.
    "92.2 % [90.1, 94.0]"; "n/a" without a value."""
    from algorithms.metrics.intervals import fmt_interval

    x = (block.get("accuracy") or {}).get(method)
    if x is None:
        return "n/a"
    iv = interval_of(block, method, kind)
    return fmt_interval(x, iv if iv else (None, None))


def metres(x) -> str:
    """A distance (m), "n/a" for ``None``."""
    return "n/a" if x is None else f"{x:.2f} m"


def gate(par: dict) -> str:
    """Human-readable gate of an extension parameter set."""
    lam = par.get("skip_cost")
    if lam is None:
        return "none (min(n, m) pairs)"
    if par.get("cost") == "normalized":
        return f"{math.sqrt(lam):g} sigma"
    if par.get("cost") == "log":
        return f"ln({math.exp(math.sqrt(lam)):.2f})^2 (relative error > {100 * (math.exp(math.sqrt(lam)) - 1):.0f} %)"
    return f"{lam:g} m^2 (range and depth more than {math.sqrt(lam):.1f} m apart)"


def cost_name(par: dict) -> str:
    """Human-readable cost of an extension parameter set."""
    if par.get("cost") != "normalized":
        return str(par.get("cost"))
    out = (f"normalized, sigma = {par.get('sigma_px'):g} px z^2/(f h) + {par.get('sigma_0_m'):g} m")
    if par.get("amp_weight"):
        out += f", + amplitude cue x {par['amp_weight']:g}"
    return out


def cue_name(par: dict) -> str:
    """Human-readable depth cue of an extension parameter set."""
    return ("predicted range (nearest point of the box-bottom road segment)" if par.get("cue") == "range"
            else "bottom-centre road point")


def rank_name(par: dict) -> str:
    """Human-readable rank order of an extension parameter set."""
    return "predicted-range order" if par.get("rank_by") == "depth" else "box bottoms (Eq. 29)"


def variant_bests(ext: dict) -> str:
    """Best calibration accuracy of each (cue, rank order) variant over its costs and gates, e.g. for the text."""
    parts = []
    for cue, rank_by in GP_CUES:
        accs = [g["accuracy"] for g in ext.get("grid", []) if g.get("cue", "depth") == cue
                and g.get("rank_by", "bottom") == rank_by and g["accuracy"] is not None]
        if accs:
            parts.append(f"{cue_name({'cue': cue})} with rank order {rank_name({'rank_by': rank_by})} "
                         f"{pct(max(accs))}")
    return "; ".join(parts)
