"""The paper's claims, each held against exact counts of the renderer's source and against time measured here.

Every figure comes from `count_many` (the counting subprocess) or from timing the compiled kernels; nothing
here is a second hand-written model of a method. Normalisation cost = the interpolate + normalize stages
(what a method does; the shade stage is the same for every method of kind RAW/UNIT).
"""
from __future__ import annotations

import numpy as np

from .counter import count_many

OPS4 = ("add", "mul", "div", "sqrt")
WORKLOAD_TRIANGLES = 1000


def _norm(r: dict) -> dict:
    """interpolate + normalize counts of one count_ops result."""
    return {op: r["interpolate"].get(op, 0) + r["normalize"].get(op, 0) for op in r["total"]}


def _diff(a: dict, b: dict) -> dict:
    return {op: a.get(op, 0) - b.get(op, 0) for op in set(a) | set(b)}


def _fmt(d: dict, ops=OPS4) -> str:
    return ", ".join(f"{d.get(op, 0):g} {op}" for op in ops if d.get(op, 0)) or "0"


def workload_counts(spec, vectors: str = "N", pixels: float = 100.0, count: int = WORKLOAD_TRIANGLES,
                    seed: int = 0) -> dict:
    """Counts summed over the spans of `count` seeded random triangles of ~`pixels` px (workload.py):
    per triangle and per pixel, per stage."""
    from ..workload import triangle_spans

    L, _ = triangle_spans(count, pixels=pixels, seed=seed)
    u, c = np.unique(L, return_counts=True)
    res = count_many([(spec, int(x), vectors) for x in u])
    stages = ("interpolate", "normalize", "shade", "total")
    tot = {s: {} for s in stages}
    for r, ci in zip(res, c):
        for s in stages:
            for op, v in r[s].items():
                tot[s][op] = tot[s].get(op, 0) + int(ci) * v
    npx = int(L.sum())
    return {"per_triangle": {s: {op: v / count for op, v in d.items()} for s, d in tot.items()},
            "per_px": {s: {op: v / npx for op, v in d.items()} for s, d in tot.items()},
            "pixels_per_triangle": npx / count, "mean_span": float(L.mean()), "spans": int(L.size)}


def k_histogram(spec, vectors: str = "N", span: int | None = None, pixels: float | None = None,
                count: int = WORKLOAD_TRIANGLES, seed: int = 0) -> dict:
    """binary:k=auto: {k: spans} chosen on what `shadelab ops` counts (one span of `span` px, or the spans
    of the seeded workload of ~`pixels`-px triangles), each span with the counting run's own vectors
    (`counting.default_inputs`), so the histogram is of the very spans counted. {} for a fixed k."""
    from ..spans.bound import chosen_k
    from ..spans.registry import parse_method
    from ..workload import triangle_spans
    from .counting import default_inputs

    ms = parse_method(spec)
    if ms.params.get("k") != "auto":
        return {}
    nvec = 1 if vectors == "N" else 3
    if span is not None:
        u, c = np.array([span]), np.array([1])
    else:
        L, _ = triangle_spans(count, pixels=pixels, seed=seed)
        u, c = np.unique(L, return_counts=True)
    rows = [default_inputs(int(x), nvec) for x in u]
    ks = chosen_k(ms, u, np.stack([r[0] for r in rows]), np.stack([r[1] for r in rows]), nvec)
    hist: dict[int, int] = {}
    for k, ci in zip(ks.tolist(), c.tolist()):
        hist[k] = hist.get(k, 0) + int(ci)
    return dict(sorted(hist.items()))


def _wl_norm(w: dict) -> dict:
    return {op: w["per_triangle"]["interpolate"].get(op, 0) + w["per_triangle"]["normalize"].get(op, 0)
            for op in w["per_triangle"]["total"]}


def _solve_ratio(tb: dict, tp: dict, target: float = 0.92):
    """With add = mul = 1 and div = sqrt = r, the r where cost(tb) / cost(tp) = target (None if none > 0)."""
    A = tb["add"] + tb["mul"] - target * (tp["add"] + tp["mul"])
    B = tb["div"] + tb["sqrt"] - target * (tp["div"] + tp["sqrt"])
    if B == 0:
        return None
    r = -A / B
    return r if r > 0 else None


def _cost(d: dict, c: dict) -> float:
    return float(sum(d.get(op, 0) * c[op] for op in OPS4))


def binary_k2_rules() -> list[str]:
    """The k = 2 rules the time claims try in each layout (the fastest counts): every choice of binary's
    tail and divisor parameters, as the registry declares them."""
    from ..spans.binary import DIVISOR, TAIL

    return [f"tail={t},divisor={d}" for d in DIVISOR.choices for t in TAIL.choices]


def paper_claims(measure: bool = True) -> list[dict]:
    out = []
    K = range(1, 7)

    # batch every count this function needs (one subprocess)
    jobs = [("phong-scalar", 100, "N"), ("phong", 100, "N"), ("binary:k=2", 100, "N")]
    for k in K:
        S = 1 << k
        for m in (3, 4):
            for v in ("N", "NLV"):
                jobs += [(f"binary:k={k}", S * m + 1, v), ("phong-scalar", S * m + 1, v)]
    count_many(jobs)

    # 1. Phong's per-pixel normalisation
    r = count_many([("phong-scalar", 100, "N")])[0]["normalize"]
    per = {op: r[op] / 100 for op in r}
    ok = per["mul"] == 3 and per["add"] == 2 and per["sqrt"] == 1 and per["div"] == 3
    fast = count_many([("phong", 100, "N")])[0]["normalize"]
    out.append({"claim": "Phong normalises every vector at every pixel: 3 mul, 2 add, 1 sqrt, 3 div",
                "paper": "3 mul, 2 add, 1 sqrt, 3 div per vector per pixel",
                "measured": f"phong-scalar: {_fmt(per)} per vector per pixel (+ {per['cmp']:g} cmp for the "
                            f"zero-vector test; + 3 add for N += dN in interpolate)",
                "verdict": "holds" if ok else "does not hold",
                "note": "exact count of spans/scalar.py:normalize3; the project's fast phong instead does "
                        f"{_fmt({op: fast[op] / 100 for op in fast})} (one 1/sqrt, then 3 mul)"})

    # 2. per interior point of the binary interpolation: marginal cost of a segment, k vs k+1
    def seg(k, v="N"):
        S = 1 << k
        a, b = count_many([(f"binary:k={k}", S * 3 + 1, v), (f"binary:k={k}", S * 4 + 1, v)])
        return _diff(_norm(b), _norm(a))

    pts = []
    for k in range(1, 6):
        d = _diff(seg(k + 1), seg(k))  # (2^(k+1) - 1) - (2^k - 1) = 2^k more interior points
        pts.append({op: v / (1 << k) for op, v in d.items()})
    same = all(p == pts[0] for p in pts)
    ip = pts[0]
    ok = same and ip["add"] == 4 and ip["div"] == 3 and ip["sqrt"] == 1 and ip["mul"] == 0
    over = _diff(seg(2), {op: 3 * v for op, v in ip.items()})
    out.append({"claim": "binary interpolation costs 4 add, 3 div, 1 sqrt and no multiplication per interior "
                         "point",
                "paper": "4 add, 3 div, 1 sqrt, 0 mul",
                "measured": f"{_fmt(ip)}, {ip['mul']:g} mul per interior point (every k = 1..6); per segment "
                            f"besides: {_fmt(over, ('add', 'mul', 'div', 'sqrt', 'cmp'))}",
                "verdict": "holds" if ok else "does not hold",
                "note": "marginal count per extra interior point (segments of 2^(k+1) vs 2^k, same span); the "
                        "segment's end costs a normalisation (3 mul, 2 add, 1 sqrt, 3 div), its DDA step 3 add, "
                        "and cos θ = A·B 3 mul + 2 add, 2 + 2cosθ 1 add"})

    # 3. multiplications removed per segment, and 4. the tripling for N, L, V
    removed = {}
    for v in ("N", "NLV"):
        for k in K:
            S = 1 << k
            b3, p3, b4, p4 = count_many([(f"binary:k={k}", S * 3 + 1, v), ("phong-scalar", S * 3 + 1, v),
                                         (f"binary:k={k}", S * 4 + 1, v), ("phong-scalar", S * 4 + 1, v)])
            removed[v, k] = (_norm(p4)["mul"] - _norm(p3)["mul"]) - (_norm(b4)["mul"] - _norm(b3)["mul"])
    forms = {k: 3 * ((1 << k) - 2) for k in K}
    ok = all(removed["N", k] == forms[k] for k in K)
    out.append({"claim": "inside a segment of 2^k pixels the method removes 3(2^k − 2) multiplications per "
                         "vector",
                "paper": "3(2^k − 2) (damaged text; alternative reading 3·2^k − 2)",
                "measured": "k=1..6: " + ", ".join(f"{removed['N', k]}" for k in K)
                            + " = 3(2^k − 2): " + ", ".join(str(forms[k]) for k in K),
                "verdict": "holds" if ok else "does not hold",
                "note": "the exact counts confirm the reading 3(2^k − 2), not 3·2^k − 2: Phong pays 3 mul at each "
                        "of the 2^k pixels, the method 3 for the segment end's normalisation and 3 for cos θ. "
                        "Per span it pays 3 mul more (ΔN·2^k), and it removes no division (3 per point either "
                        "way)"})
    ok = all(removed["NLV", k] == 3 * removed["N", k] for k in K)
    out.append({"claim": "three times as many when L and V are interpolated the same way",
                "paper": "3 × 3(2^k − 2) = 9(2^k − 2)",
                "measured": "NLV, k=1..6: " + ", ".join(str(removed["NLV", k]) for k in K),
                "verdict": "holds" if ok else "does not hold",
                "note": "the interpolate and normalize stages run once per vector (nvec = 3); the shade stage "
                        "is the same for both methods (it still normalises H = L + V per pixel: 1 sqrt, 1 div)"})

    # 5. the 8 % time claim
    ws = {m: workload_counts(m, "N") for m in ("phong-scalar", "binary:k=2", "binary:k=2,tail=exact", "phong")}
    tp, tb, te = _wl_norm(ws["phong-scalar"]), _wl_norm(ws["binary:k=2"]), _wl_norm(ws["binary:k=2,tail=exact"])
    ppt = ws["phong-scalar"]["pixels_per_triangle"]
    counts_txt = (f"per triangle ({ppt:.1f} px, spans {ws['phong-scalar']['mean_span']:.2f} px on average): "
                  f"phong-scalar {_fmt(tp)}; binary:k=2 {_fmt(tb)}")
    # long spans: the per-segment limit (X -> inf), from the counts at X = 4m + 1
    lim_p, lim_b = _diff(*[_norm(r) for r in count_many([("phong-scalar", 17, "N"), ("phong-scalar", 13, "N")])]), \
        _diff(*[_norm(r) for r in count_many([("binary:k=2", 17, "N"), ("binary:k=2", 13, "N")])])
    r_tri = _solve_ratio(tb, tp)
    r_long = _solve_ratio(lim_b, lim_p)
    meas = None
    costs = None
    claim8 = ("for an average triangle of 100 pixels, at k = 2, normalisation time drops by 8 % "
              "(measured on this machine)")
    if measure:
        from ..bench.spanbatch import short_lengths
        from .measure import paired_ratio, time_methods
        from .opcost import measure_opcosts

        oc = measure_opcosts(n=2_000_000, repeats=3)["float32"]
        costs = {"throughput": oc["throughput_ns"], "latency": oc["latency_ns"]}
        scalar = [f"binary:k=2,{v}" for v in binary_k2_rules()]
        vector = [f"{b},layout=soa" for b in scalar]
        specs = ["phong-scalar", "phong", *scalar, *vector]
        tm = time_methods(specs, short_lengths(32768), nvec=1, shade=False)
        meas = {s: tm[s]["ns_per_px"] for s in specs}
        best_s = min(scalar, key=meas.get)
        best_v = min(vector, key=meas.get)
        pred = {kind: (_cost(tb, c) / _cost(tp, c) - 1) * 100 for kind, c in costs.items()}
        note = ("compiled (fastmath, float32) span fill + normalisation over the seeded spans of ~100-px "
                "triangles, N only, no lighting, median of paired interleaved rounds, all in one run; "
                "k = 2 with both tail and both divisor rules in each layout, the fastest taken; ")
        for side, base, best, pool in (
                ("scalar against scalar", "phong-scalar", best_s, scalar),
                ("vectorised against vectorised", "phong", best_v, vector)):
            ratio = paired_ratio(tm, base, best)
            others = ", ".join(f"{_short(s)} {meas[s]:.2f}" for s in pool if s != best)
            out.append({"claim": f"{claim8}: {side}",
                        "paper": "−8 %",
                        "measured": f"{(ratio - 1) * 100:+.0f} % ({_short(best)} {meas[best]:.2f} vs {base} "
                                    f"{meas[base]:.2f} ns/px; the other rules: {others})"
                                    + (f"; predicted from counts × op costs: {pred['throughput']:+.1f} % "
                                       f"(throughput), {pred['latency']:+.1f} % (latency)" if base == "phong-scalar"
                                       else ""),
                        "verdict": "holds" if (ratio - 1) * 100 <= -8 + 2 else "does not hold",
                        "note": note + (counts_txt + "; the extended last segment adds div and sqrt, and short "
                                        "spans pay per-segment work that op counts do not price"
                                        if base == "phong-scalar" else
                                        "binary:layout=soa computes every segment of a batch level by level in "
                                        "vector loops (spans/binary_soa.py); phong is a multiply-add per "
                                        "component and a vectorised rsqrt per pixel")})
    else:
        for side in ("scalar against scalar", "vectorised against vectorised"):
            out.append({"claim": f"{claim8}: {side}", "paper": "−8 %", "measured": "not measured (--no-measure)",
                        "verdict": "not measured", "note": counts_txt})
    r_exact = _solve_ratio(te, tp)
    cpu = (f"; this CPU: div/mul = {costs['throughput']['div'] / costs['throughput']['mul']:.1f}, sqrt/mul = "
           f"{costs['throughput']['sqrt'] / costs['throughput']['mul']:.1f} by throughput, "
           f"{costs['latency']['div'] / costs['latency']['mul']:.1f} / "
           f"{costs['latency']['sqrt'] / costs['latency']['mul']:.1f} by latency" if costs else "")
    out.append({"claim": "the 8 % drop for 100-px triangles at k = 2 under some op costs (counts × cost, "
                         "add = mul = 1, div = sqrt = r)",
                "paper": "−8 %",
                "measured": ("no r > 0 gives −8 %" if r_tri is None else f"−8 % at r = {r_tri:.2f}")
                            + f" (binary:k=2 executes {tb['div']:.0f} div, {tb['sqrt']:.0f} sqrt, {tb['add']:.0f} add "
                              f"per triangle against phong-scalar's {tp['div']:.0f}, {tp['sqrt']:.0f}, {tp['add']:.0f}; "
                            + ("with tail=exact no r either" if r_exact is None else f"tail=exact: r = {r_exact:.2f}")
                            + ")" + cpu,
                "verdict": "does not hold" if r_tri is None else "holds under stated op costs",
                "note": "with the paper's tail rule the short spans (≈ 6.5 px) extrapolate the last segment and "
                        "execute more div and sqrt than Phong, and it saves only ~51 of 299 mul per triangle, so "
                        "no cost ratio with div ≥ mul gives a drop: the figure must come from long spans"})
    out.append({"claim": "the 8 % drop at k = 2 on long spans under the op costs of the paper's era",
                "paper": "−8 %",
                "measured": (f"−8 % at r = div/mul = sqrt/mul = {r_long:.2f} (add = mul)" if r_long else
                             "no r gives −8 %") + f"; per 4 px: phong-scalar {_fmt(lim_p)}, binary {_fmt(lim_b)}"
                            + cpu,
                "verdict": "holds under stated op costs" if r_long else "does not hold",
                "note": "per 4-pixel segment of a long span the method saves 6 of 12 mul and nothing else; that "
                        f"is 8 % of the time when a div and a sqrt each cost ~{r_long or 0:.1f} mul (plausible for "
                        "an FPU of the paper's era, not for this CPU"
                        + (f", whose costs predict {(_cost(lim_b, costs['throughput']) / _cost(lim_p, costs['throughput']) - 1) * 100:+.1f} % by throughput and "
                           f"{(_cost(lim_b, costs['latency']) / _cost(lim_p, costs['latency']) - 1) * 100:+.1f} % by latency" if costs else "")
                        + ")"})

    # 6. "meant for high-performance graphics"
    if meas:
        best = min([best_s, best_v], key=meas.get)
        out.append({"claim": "the approach is meant for high-performance graphics",
                    "paper": "faster than Phong",
                    "measured": f"the fastest binary ({_short(best)}) {meas[best]:.2f} ns/px vs phong "
                                f"{meas['phong']:.2f} and phong-scalar {meas['phong-scalar']:.2f} ns/px "
                                f"(100-px triangles, N, the run above)",
                    "verdict": "holds" if meas[best] < min(meas["phong"], meas["phong-scalar"]) else
                    "does not hold",
                    "note": "on a current CPU multiplications are FMA-fused and nearly free: what the method "
                            "removes costs less than what it adds (a normalised endpoint per segment, the "
                            "sqrt → div chain per level, per-segment bookkeeping), in registers span by span "
                            "and vectorised across segments alike; `shadelab bench --suite normalization` has "
                            "long spans, N+L+V and lighting too"})
    else:
        out.append({"claim": "the approach is meant for high-performance graphics", "paper": "faster than Phong",
                    "measured": "not measured (--no-measure)", "verdict": "not measured", "note": counts_txt})
    out.append(density_claim(measure))
    return out + literature_claims()


#: A case counts as "fewer" (or "more") artifacts when the angular methods' temporal error is below (above)
#: phong's by more than this fraction; within it the two are the same.
SAME_WITHIN = 0.05


def literature_claims(study: dict | None = None) -> list[dict]:
    """Claims of the literature the paper builds on, held against the committed run of
    benchmarks/truth_study.py (its figures ship as shadelab/data/truth_study.json; `study` stands in for
    them): Kuijk & Blake (1989)."""
    import json
    from importlib import resources

    claim = "angular interpolation gives fewer artifacts on moving objects than linear"
    row = {"claim": claim + " (the literature's: Kuijk & Blake 1989)",
           "paper": "Kuijk & Blake 1989, cited by the paper: fewer artifacts on moving objects (not measured there)"}
    try:
        if study is None:
            study = json.loads(resources.files("shadelab").joinpath("data/truth_study.json").read_text())
    except (FileNotFoundError, OSError):
        return [{**row, "measured": "not measured: no run of benchmarks/truth_study.py",
                 "verdict": "not measured", "note": "python benchmarks/truth_study.py writes the figures"}]
    cases, angular, linear = study["cases"], study["angular"], study["linear"]

    def ratios(key_lin, get_ang):
        return {m: [get_ang(c, m) / c[key_lin] for c in cases if c[key_lin]] for m in angular}

    obj = ratios("linear_temporal_mean", lambda c, m: c["angular"][m]["temporal_mean"])
    light = ratios("light_linear_temporal_mean", lambda c, m: c["light_angular"][m])
    fewer, more = [], []
    for c in cases:
        r = [c["angular"][m]["temporal_mean"] / c["linear_temporal_mean"] for m in angular]
        if all(v < 1 - SAME_WITHIN for v in r):
            fewer.append(f"{c['mesh']} at {c['size']}²")
        elif all(v > 1 + SAME_WITHIN for v in r):
            more.append(f"{c['mesh']} at {c['size']}²")

    def span(rs):
        return f"{min(rs):.3f}–{max(rs):.3f}" if rs else "–"

    om, lm = study["object_motion"], study["light_motion"]
    measured = ("temporal error against truth (mean levels, pixel-frames), angular / linear: under object "
                f"motion ({om['frames']} frames over {om['degrees']:g}°) "
                + ", ".join(f"{m} / {linear} {span(obj[m])}" for m in angular)
                + f"; under light motion ({lm['frames']} frames over {lm['degrees']:g}°) "
                + ", ".join(f"{m} / {linear} {span(light[m])}" for m in angular)
                + f"; over {len(cases)} cases (sphere and torus, 3 tessellations, 2 sizes)")
    n = len(cases)
    verdict = "holds" if len(fewer) == n else "holds where " + ", ".join(fewer) if fewer else "does not hold"
    measured += (f"; fewer in {len(fewer)}, more in {len(more)}, the same (within {SAME_WITHIN:.0%}) in "
                 f"{n - len(fewer) - len(more)} of {n}")
    gour = [c["gouraud_temporal_mean"] / c["linear_temporal_mean"] for c in cases if c["linear_temporal_mean"]]
    return [{**row, "measured": measured, "verdict": verdict,
             "note": f"a case counts when both angular methods ({', '.join(angular)}) are more than "
                     f"{SAME_WITHIN:.0%} below {linear}. The crawl comes from the mesh (its vertex normals, its "
                     f"triangles) and is the same whichever way the normals are interpolated between them; "
                     f"Gouraud's linear colour interpolation crawls {span(gour)}× as much as {linear} under the "
                     f"same object motion. The run: {study['source']}; the analysis: docs/methods.md"}]


#: triangle sizes (px) of the density claim: each 4x the last, i.e. the same mesh at twice the resolution
DENSITY_PIXELS = (25, 100, 400, 1600, 6400)


def density_claim(measure: bool = True) -> dict:
    """"k = 1, 2, ..., chosen from the density of the pixel grid": binary:k=auto on the seeded workloads of
    triangles of more and more pixels (the same normal turn per span: a finer grid), against the fixed k
    (tail=exact) of equal largest error; times by the normalization suite's harness where measured."""
    from ..spans.bound import chosen_k, segment_ends, span_error_deg
    from ..workload import span_vectors, triangle_spans
    from .measure import time_methods

    auto = "binary:k=auto,tail=exact"
    fixed = [f"binary:k={k},tail=exact" for k in range(1, 11)]
    parts, holds, rows = [], True, []
    for P in DENSITY_PIXELS:
        L, _ = triangle_spans(WORKLOAD_TRIANGLES // 5, pixels=P, seed=0)
        a0, da = span_vectors(L, 1, seed=0)
        ks = chosen_k(auto, L, a0, da, 1)
        err = {s: span_error_deg(s, L, a0, da) for s in [auto] + fixed}
        equal = [s for s in fixed if err[s] <= err[auto]]
        best = equal[-1] if equal else None  # the largest such k: the fewest segment ends
        ends = {s: segment_ends(L, ks if s == auto else np.full(len(L), int(s.split("k=")[1].split(",")[0])), True)
                / L.sum() for s in [auto] + ([best] if best else [])}
        row = {"P": P, "mean_span": float(L.mean()), "mean_k": float(ks.mean()), "err": err[auto],
               "best": best, "ends": ends}
        if measure:
            specs = ["phong-scalar", auto] + ([best] if best else [])
            tm = time_methods(specs, L, nvec=1, shade=False, rounds=5, inputs=(a0, da))
            row["ns"] = {sp: tm[sp]["ns_per_px"] for sp in specs}
        rows.append(row)
    for prev, r in zip(rows, rows[1:]):
        holds &= r["mean_k"] >= prev["mean_k"]
    # no fixed k as accurate, or one that is but normalises more segment ends per pixel
    better = [r["P"] for r in rows if not r["best"] or r["ends"][auto] < r["ends"][r["best"]]]
    holds &= all(r["P"] in better for r in rows if r["P"] >= 400)
    for r in rows:
        b = r["best"]
        t = (f"; {r['ns'][auto]:.2f} ns/px vs " + (f"k={_k(b)} {r['ns'][b]:.2f}, " if b else "")
             + f"phong-scalar {r['ns']['phong-scalar']:.2f}") if measure else ""
        parts.append(f"{r['P']} px (spans {r['mean_span']:.1f}): mean k {r['mean_k']:.2f}, max error "
                     f"{r['err']:.3f}°, segment ends/px {r['ends'][auto]:.3f}"
                     + (f" vs k={_k(b)}'s {r['ends'][b]:.3f}" if b else " (no fixed k as accurate)") + t)
    if measure:
        beats = [r["P"] for r in rows if r["ns"][auto] < r["ns"]["phong-scalar"]]
        where = (f"faster than phong-scalar at {', '.join(map(str, beats))} px" + (
            f", not at {', '.join(str(r['P']) for r in rows if r['P'] not in beats)} px"
            if len(beats) < len(rows) else "")) if beats else "faster than phong-scalar at no size"
        faster = [r["P"] for r in rows if r["best"] and r["ns"][auto] < r["ns"][r["best"]]]
        where += "; faster than the fixed k of equal error at " + (", ".join(map(str, faster)) or "no") + " px"
    else:
        where = "times not measured (--no-measure)"
    return {"claim": "k = 1, 2, ... chosen from the density of the pixel grid (binary:k=auto, tail=exact, "
                     "default budget)",
            "paper": "k chosen from the density of the pixel grid",
            "measured": "; ".join(parts) + "; " + where,
            "verdict": "holds" if holds else "does not hold",
            "note": "seeded triangles of 25..6400 px (each 4x: the grid twice as fine), spans turning 0.5-20°, "
                    "N; k per span from the error bound (docs/methods.md); 'equal error': the largest fixed k "
                    "whose largest angle error against float64 Phong is no larger than k=auto's. Holds when "
                    "the mean k rises with the density and, from 400 px on, no fixed k is as accurate or k=auto "
                    "normalises fewer segment ends per pixel than it"}


def _k(spec: str) -> str:
    return spec.split("k=")[1].split(",")[0]


def _short(spec: str) -> str:
    """`binary:k=2,tail=exact,divisor=per-point,layout=soa` -> `binary:k=2,tail=exact,layout=soa`."""
    from ..tables import method_label

    return method_label(spec).replace(", ", ",")
