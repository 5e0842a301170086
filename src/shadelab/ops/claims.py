"""The paper's claims, each held against exact counts of the renderer's source and against time measured here.

Every figure comes from `count_many` (the counting subprocess) or from timing the compiled kernels; nothing
here is a second hand-written model of a method. Normalisation cost = the interpolate + normalize stages
(what a method does; the shade stage is the same for every method of kind RAW/UNIT).
"""
from __future__ import annotations

import numpy as np

from ..spans.counts import ARITHMETIC as OPS4
from .counter import count_many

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
    (`counting.default_inputs`), so the histogram is of the very spans counted; equal-angle:k=auto chooses
    per vector: {k: span vectors}. {} for a fixed k."""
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
    for k, ci in zip(ks.reshape(len(u), -1).tolist(), c.tolist()):  # equal-angle: a k per span and vector
        for kj in k:
            hist[kj] = hist.get(kj, 0) + int(ci)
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


class Evidence:
    """What the claims are held against, each part computed once, on the first claim that asks: exact
    counts (`count_many` caches them), the seeded workload's counts, and with `measure` one timing run of
    the k = 2 rules against the Phong baselines and this CPU's op costs."""

    def __init__(self, measure: bool):
        self.measure = measure
        self._memo: dict = {}

    def once(self, key: str, compute):
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]

    def phong_per_px(self) -> dict:
        """phong-scalar per vector and per pixel more (spans of 101 against 100 px, N):
        {"normalize": counts, "interpolate": counts}."""
        def run():
            a, b = count_many([("phong-scalar", 100, "N"), ("phong-scalar", 101, "N")])
            return {s: _diff(b[s], a[s]) for s in ("normalize", "interpolate")}

        return self.once("phong_per_px", run)

    def workload(self) -> dict:
        return self.once("workload", lambda: {m: workload_counts(m, "N") for m in WORKLOAD_METHODS})

    def costs(self) -> dict | None:
        """This CPU's float32 ns per op, {"throughput": {op: ns}, "latency": {op: ns}} (None without measure)."""
        def run():
            from .opcost import measure_opcosts

            oc = measure_opcosts(n=2_000_000, repeats=3)["float32"]
            return {"throughput": oc["throughput_ns"], "latency": oc["latency_ns"]}

        return self.once("costs", run) if self.measure else None

    def timing(self) -> dict | None:
        """One run (`bench.runner`, the benchmark's harness) of phong-scalar, phong and every k = 2 rule in
        both layouts over the spans of seeded ~100-px triangles, N only, no lighting; None without measure."""
        if not self.measure:
            return None
        self.costs()  # op costs first, on a machine not yet warmed by the span kernels (as it always was)
        return self.once("timing", _time_k2_rules)


WORKLOAD_METHODS = ("phong-scalar", "binary:k=2", "binary:k=2,tail=exact", "phong")
CLAIM8 = ("for an average triangle of 100 pixels, at k = 2, normalisation time drops by 8 % "
          "(measured on this machine)")


def _per(d: dict, n: int) -> dict:
    return {op: v / n for op, v in d.items()}


def _time_k2_rules() -> dict:
    from ..bench.spanbatch import short_lengths
    from ..bench.suites import time_span_methods
    from ..spans.registry import parse_method

    scalar = [str(parse_method(f"binary:k=2,{v},layout=scalar")) for v in binary_k2_rules()]
    vector = [str(parse_method(f"binary:k=2,{v},layout=soa")) for v in binary_k2_rules()]
    specs = ["phong-scalar", "phong", *scalar, *vector]
    rounds = 7
    tm = time_span_methods(specs, short_lengths(32768), nvec=1, shade=False, rounds=rounds)
    return {"res": tm, "ns": {s: tm[s]["ns_per_px"] for s in specs}, "scalar": scalar, "vector": vector,
            "rounds": rounds}


def _jobs() -> list:
    """Every count the claims below need at fixed spans, so that one subprocess makes them all."""
    jobs = [("phong-scalar", 100, "N"), ("phong-scalar", 101, "N"), ("phong", 100, "N"),
            ("phong-scalar", 13, "N"), ("phong-scalar", 17, "N"), ("binary:k=2", 13, "N"),
            ("binary:k=2", 17, "N")]
    for k in K_RANGE:
        S = 1 << k
        for m in (3, 4):
            for v in ("N", "NLV"):
                jobs += [(f"binary:k={k}", S * m + 1, v), ("phong-scalar", S * m + 1, v)]
    return jobs


K_RANGE = range(1, 7)


def claim_phong_normalisation(ev: Evidence) -> list[dict]:
    per, dda = ev.phong_per_px()["normalize"], ev.phong_per_px()["interpolate"]
    ok = per["mul"] == 3 and per["add"] == 2 and per["sqrt"] == 1 and per["div"] == 3
    fast = _per(count_many([("phong", 100, "N")])[0]["normalize"], 100)
    return [{"claim": "Phong normalises every vector at every pixel: 3 mul, 2 add, 1 sqrt, 3 div",
             "paper": "3 mul, 2 add, 1 sqrt, 3 div per vector per pixel",
             "measured": f"phong-scalar: {_fmt(per)} per vector per pixel (+ {per['cmp']:g} cmp for the "
                         f"zero-vector test; + {_fmt(dda)} for N += dN in interpolate)",
             "verdict": "holds" if ok else "does not hold",
             "note": "exact count of spans/scalar.py:normalize3; the project's fast phong instead does "
                     f"{_fmt(fast)} per vector per pixel"}]


def _segment(k: int, v: str = "N") -> dict:
    """interpolate + normalize of one more segment of 2^k pixels (spans of 4 and 3 segments)."""
    S = 1 << k
    a, b = count_many([(f"binary:k={k}", S * 3 + 1, v), (f"binary:k={k}", S * 4 + 1, v)])
    return _diff(_norm(b), _norm(a))


def claim_binary_interior_point(ev: Evidence) -> list[dict]:
    # segments of 2^(k+1) against 2^k pixels: (2^(k+1) - 1) - (2^k - 1) = 2^k more interior points
    pts = {k: _per(_diff(_segment(k + 1), _segment(k)), 1 << k) for k in K_RANGE[:-1]}
    same = all(p == pts[1] for p in pts.values())
    ip = pts[1]
    ok = same and ip["add"] == 4 and ip["div"] == 3 and ip["sqrt"] == 1 and ip["mul"] == 0
    over = _diff(_segment(2), {op: 3 * v for op, v in ip.items()})
    n3, dda = ev.phong_per_px()["normalize"], ev.phong_per_px()["interpolate"]
    rest = _diff(_diff(over, n3), dda)
    ks = f"k = {K_RANGE[0]}..{K_RANGE[-1]}"
    every = (f"the same for every {ks}" if same else
             "not the same for every k: " + "; ".join(f"{k}→{k + 1}: {_fmt(p)}" for k, p in pts.items()))
    cols = ("add", "mul", "div", "sqrt", "cmp")
    return [{"claim": "binary interpolation costs 4 add, 3 div, 1 sqrt and no multiplication per interior "
                      "point",
             "paper": "4 add, 3 div, 1 sqrt, 0 mul",
             "measured": f"{_fmt(ip)}, {ip['mul']:g} mul per interior point ({every}); per segment besides: "
                         f"{_fmt(over, cols)}",
             "verdict": "holds" if ok else "does not hold",
             "note": "marginal count per extra interior point (segments of 2^(k+1) vs 2^k, same span); of the "
                     f"segment's own work, its end's normalisation is {_fmt(n3, cols)} and its DDA step "
                     f"{_fmt(dda, cols)} (phong-scalar's per pixel), and the remaining {_fmt(rest, cols)} are "
                     "cos θ = A·B, 2 + 2cos θ and the stability and zero-end tests"}]


def _per_segment(v: str, k: int) -> dict:
    """interpolate + normalize per extra segment of 2^k pixels and per span besides, for binary:k and
    phong-scalar: {"binary"|"phong": {"segment": counts, "span": counts}} (a span of m segments costs
    span + m * segment)."""
    S = 1 << k
    b3, p3, b4, p4 = count_many([(f"binary:k={k}", S * 3 + 1, v), ("phong-scalar", S * 3 + 1, v),
                                 (f"binary:k={k}", S * 4 + 1, v), ("phong-scalar", S * 4 + 1, v)])
    out = {}
    for name, three, four in (("binary", b3, b4), ("phong", p3, p4)):
        seg = _diff(_norm(four), _norm(three))
        out[name] = {"segment": seg, "span": _diff(_norm(three), {op: 3 * n for op, n in seg.items()})}
    return out


def _removed(ev: Evidence) -> dict:
    """(vectors, k) -> multiplications per segment Phong pays and binary does not."""
    return ev.once("removed", lambda: {(v, k): _per_segment(v, k)["phong"]["segment"]["mul"]
                                       - _per_segment(v, k)["binary"]["segment"]["mul"]
                                       for v in ("N", "NLV") for k in K_RANGE})


def claim_mul_removed(ev: Evidence) -> list[dict]:
    removed = _removed(ev)
    forms = {k: 3 * ((1 << k) - 2) for k in K_RANGE}
    other = {k: 3 * (1 << k) - 2 for k in K_RANGE}
    ok = all(removed["N", k] == forms[k] for k in K_RANGE)
    segs = {k: _per_segment("N", k) for k in K_RANGE}
    if ok:
        reading = "the exact counts confirm the reading 3(2^k − 2), not 3·2^k − 2"
    elif all(removed["N", k] == other[k] for k in K_RANGE):
        reading = "the exact counts give the other reading, 3·2^k − 2, not 3(2^k − 2)"
    else:
        reading = "the exact counts match neither reading, 3(2^k − 2) nor 3·2^k − 2"

    def one(key):  # a figure the same at every k, or its value per k
        vals = [key(k) for k in K_RANGE]
        return f"{vals[0]:g}" if len(set(vals)) == 1 else "/".join(f"{x:g}" for x in vals) + " (k = 1..6)"

    phong_px = one(lambda k: segs[k]["phong"]["segment"]["mul"] / (1 << k))
    binary_seg = one(lambda k: segs[k]["binary"]["segment"]["mul"])
    span_more = one(lambda k: segs[k]["binary"]["span"]["mul"] - segs[k]["phong"]["span"]["mul"])
    div_removed = [segs[k]["phong"]["segment"]["div"] - segs[k]["binary"]["segment"]["div"] for k in K_RANGE]
    div_txt = ("it removes no division" if not any(div_removed) else
               "it removes " + "/".join(f"{d:g}" for d in div_removed) + " div per segment (k = 1..6)")
    return [{"claim": "inside a segment of 2^k pixels the method removes 3(2^k − 2) multiplications per "
                      "vector",
             "paper": "3(2^k − 2) (damaged text; alternative reading 3·2^k − 2)",
             "measured": "k=1..6: " + ", ".join(f"{removed['N', k]:g}" for k in K_RANGE)
                         + " against 3(2^k − 2): " + ", ".join(str(forms[k]) for k in K_RANGE),
             "verdict": "holds" if ok else "does not hold",
             "note": f"{reading}: Phong pays {phong_px} mul at each of the 2^k pixels, the method {binary_seg} "
                     f"per segment (its end's normalisation and cos θ). Per span it pays {span_more} mul more "
                     f"besides (ΔN·2^k), and {div_txt}"}]


def claim_tripled_for_nlv(ev: Evidence) -> list[dict]:
    removed = _removed(ev)
    ok = all(removed["NLV", k] == 3 * removed["N", k] for k in K_RANGE)
    p, b = count_many([("phong-scalar", 13, "NLV"), ("binary:k=2", 13, "NLV")])
    shade = _per(p["shade"], 13)
    same = p["shade"] == b["shade"]
    return [{"claim": "three times as many when L and V are interpolated the same way",
             "paper": "3 × 3(2^k − 2) = 9(2^k − 2)",
             "measured": "NLV, k=1..6: " + ", ".join(f"{removed['NLV', k]:g}" for k in K_RANGE),
             "verdict": "holds" if ok else "does not hold",
             "note": "the interpolate and normalize stages run once per vector (nvec = 3); the shade stage "
                     + ("is the same for both methods" if same else "differs between the methods")
                     + f" ({_fmt(shade)} per pixel for phong-scalar: it still normalises H = L + V)"}]


def _workload_norms(ev: Evidence):
    ws = ev.workload()
    return ws, _wl_norm(ws["phong-scalar"]), _wl_norm(ws["binary:k=2"]), _wl_norm(ws["binary:k=2,tail=exact"])


def _counts_txt(ev: Evidence) -> str:
    ws, tp, tb, _ = _workload_norms(ev)
    w = ws["phong-scalar"]
    return (f"per triangle ({w['pixels_per_triangle']:.1f} px, spans {w['mean_span']:.2f} px on average): "
            f"phong-scalar {_fmt(tp)}; binary:k=2 {_fmt(tb)}")


def claim_time_at_k2(ev: Evidence) -> list[dict]:
    tm = ev.timing()
    sides = (("scalar against scalar", "phong-scalar"), ("vectorised against vectorised", "phong"))
    if tm is None:
        return [{"claim": f"{CLAIM8}: {side}", "paper": "−8 %", "measured": "not measured (--no-measure)",
                 "verdict": "not measured", "note": _counts_txt(ev)} for side, _ in sides]
    _, tp, tb, _ = _workload_norms(ev)
    costs, ns = ev.costs(), tm["ns"]
    pred = {kind: (_cost(tb, c) / _cost(tp, c) - 1) * 100 for kind, c in costs.items()}
    note = ("compiled (fastmath, float32) span fill + normalisation over the seeded spans of ~100-px "
            f"triangles, N only, no lighting, median of {tm['rounds']} paired interleaved rounds "
            "(`bench.runner`, the benchmark's harness), all in one run; k = 2 with both tail and both divisor "
            "rules in each layout, the fastest taken; ")
    out = []
    for (side, base), pool in zip(sides, (tm["scalar"], tm["vector"])):
        best = min(pool, key=ns.get)
        ratio = tm["res"][best]["ratios"][base]["median"]  # t(base) / t(best) per round: > 1 = best is faster
        change = (1 / ratio - 1) * 100
        others = ", ".join(f"{_short(s)} {ns[s]:.2f}" for s in pool if s != best)
        out.append({"claim": f"{CLAIM8}: {side}",
                    "paper": "−8 %",
                    "measured": f"{change:+.0f} % time ({_short(best)} {ns[best]:.2f} vs {base} {ns[base]:.2f} "
                                f"ns/px; {base}'s time over its own, paired per round: {ratio:.2f}, > 1 = faster "
                                f"than {base}; the other rules: {others})"
                                + (f"; predicted from counts × op costs: {pred['throughput']:+.1f} % "
                                   f"(throughput), {pred['latency']:+.1f} % (latency)" if base == "phong-scalar"
                                   else ""),
                    "verdict": "holds" if change <= -8 + 2 else "does not hold",
                    "note": note + (_counts_txt(ev) + "; the extended last segment adds div and sqrt, and short "
                                    "spans pay per-segment work that op counts do not price"
                                    if base == "phong-scalar" else
                                    "binary:layout=soa computes every segment of a batch level by level in "
                                    "vector loops (spans/binary_soa.py); phong is a multiply-add per "
                                    "component and a vectorised rsqrt per pixel")})
    return out


def _cpu_txt(ev: Evidence) -> str:
    costs = ev.costs()
    if not costs:
        return ""
    t, lat = costs["throughput"], costs["latency"]
    return (f"; this CPU: div/mul = {t['div'] / t['mul']:.1f}, sqrt/mul = {t['sqrt'] / t['mul']:.1f} by "
            f"throughput, {lat['div'] / lat['mul']:.1f} / {lat['sqrt'] / lat['mul']:.1f} by latency")


def claim_op_costs_short_spans(ev: Evidence) -> list[dict]:
    ws, tp, tb, te = _workload_norms(ev)
    r_tri, r_exact = _solve_ratio(tb, tp), _solve_ratio(te, tp)
    heavy_b, heavy_p = tb["div"] + tb["sqrt"], tp["div"] + tp["sqrt"]
    return [{"claim": "the 8 % drop for 100-px triangles at k = 2 under some op costs (counts × cost, "
                      "add = mul = 1, div = sqrt = r)",
             "paper": "−8 %",
             "measured": ("no r > 0 gives −8 %" if r_tri is None else f"−8 % at r = {r_tri:.2f}")
                         + f" (binary:k=2 executes {tb['div']:.0f} div, {tb['sqrt']:.0f} sqrt, {tb['add']:.0f} add "
                           f"per triangle against phong-scalar's {tp['div']:.0f}, {tp['sqrt']:.0f}, {tp['add']:.0f}; "
                         + ("with tail=exact no r either" if r_exact is None else f"tail=exact: r = {r_exact:.2f}")
                         + ")" + _cpu_txt(ev),
             "verdict": "does not hold" if r_tri is None else "holds under stated op costs",
             "note": f"with the paper's tail rule the short spans (≈ {ws['binary:k=2']['mean_span']:.1f} px) "
                     f"extrapolate the last segment and execute {heavy_b:.0f} div + sqrt per triangle against "
                     f"Phong's {heavy_p:.0f}, and "
                     + (f"save {tp['mul'] - tb['mul']:.0f} of {tp['mul']:.0f} mul" if tp["mul"] >= tb["mul"] else
                        f"execute {tb['mul'] - tp['mul']:.0f} mul more than its {tp['mul']:.0f}")
                     + (", so no cost ratio gives a drop: the figure must come from long spans" if r_tri is None
                        else f", so the drop needs div and sqrt at {r_tri:.2f} mul")}]


def claim_long_spans(ev: Evidence) -> list[dict]:
    k = 2
    seg = _per_segment("N", k)
    lim_p, lim_b = seg["phong"]["segment"], seg["binary"]["segment"]
    r_long = _solve_ratio(lim_b, lim_p)
    saved = {op: v for op, v in _diff(lim_p, lim_b).items() if v}
    costs = ev.costs()
    if list(saved) == ["mul"]:
        what = f"saves {saved['mul']:g} of {lim_p['mul']:g} mul and nothing else"
    else:
        what = "differs by " + ", ".join(f"{v:+g} {op}" for op, v in sorted(saved.items()))
    change = {kind: (_cost(lim_b, c) / _cost(lim_p, c) - 1) * 100 for kind, c in (costs or {}).items()}
    pred = "" if not costs else (f"; this CPU's costs predict {change['throughput']:+.1f} % by throughput and "
                                 f"{change['latency']:+.1f} % by latency")
    return [{"claim": "the 8 % drop at k = 2 on long spans under the op costs of the paper's era",
             "paper": "−8 %",
             "measured": (f"−8 % at r = div/mul = sqrt/mul = {r_long:.2f} (add = mul)" if r_long else
                          "no r gives −8 %") + f"; per {1 << k} px: phong-scalar {_fmt(lim_p)}, binary {_fmt(lim_b)}"
                         + _cpu_txt(ev),
             "verdict": "holds under stated op costs" if r_long else "does not hold",
             "note": f"per {1 << k}-pixel segment of a long span the method {what}"
                     + (f"; that is 8 % of the time when a div and a sqrt each cost ~{r_long:.1f} mul (plausible "
                        "for an FPU of the paper's era)" if r_long else "")
                     + pred}]


def claim_high_performance(ev: Evidence) -> list[dict]:
    tm = ev.timing()
    claim = "the approach is meant for high-performance graphics"
    if tm is None:
        return [{"claim": claim, "paper": "faster than Phong", "measured": "not measured (--no-measure)",
                 "verdict": "not measured", "note": _counts_txt(ev)}]
    ns = tm["ns"]
    best = min(tm["scalar"] + tm["vector"], key=ns.get)
    faster = ns[best] < min(ns["phong"], ns["phong-scalar"])
    return [{"claim": claim,
             "paper": "faster than Phong",
             "measured": f"the fastest binary ({_short(best)}) {ns[best]:.2f} ns/px vs phong "
                         f"{ns['phong']:.2f} and phong-scalar {ns['phong-scalar']:.2f} ns/px "
                         f"(100-px triangles, N, the run above)",
             "verdict": "holds" if faster else "does not hold",
             "note": ("on this CPU the method's fastest rule beats both Phong kernels" if faster else
                      "on a current CPU multiplications are FMA-fused and nearly free: what the method "
                      "removes costs less than what it adds (a normalised endpoint per segment, the "
                      "sqrt → div chain per level, per-segment bookkeeping), in registers span by span "
                      "and vectorised across segments alike")
                     + "; `shadelab bench --suite normalization` has long spans, N+L+V and lighting too"}]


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
    from ..bench.suites import time_span_methods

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
            tm = time_span_methods(specs, L, nvec=1, shade=False, rounds=5, inputs=(a0, da))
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


def claim_density(ev: Evidence) -> list[dict]:
    return [density_claim(ev.measure)]


def claim_literature(ev: Evidence) -> list[dict]:
    return literature_claims()


#: The claims, in the order `shadelab ops --paper` prints them: each is one function of the evidence that
#: returns its rows. A new claim is one more function here.
CLAIMS = [claim_phong_normalisation, claim_binary_interior_point, claim_mul_removed, claim_tripled_for_nlv,
          claim_time_at_k2, claim_op_costs_short_spans, claim_long_spans, claim_high_performance,
          claim_density, claim_literature]


def paper_claims(measure: bool = True) -> list[dict]:
    """Every claim of `CLAIMS` as {claim, paper, measured, verdict, note} rows."""
    count_many(_jobs())  # the fixed-span counts of every claim in one subprocess
    ev = Evidence(measure)
    return [row for claim in CLAIMS for row in claim(ev)]


def _short(spec: str) -> str:
    """`binary:k=2,tail=exact,divisor=per-point,layout=soa` -> `binary:k=2,tail=exact,layout=soa`."""
    from ..tables import method_label

    return method_label(spec).replace(", ", ",")
