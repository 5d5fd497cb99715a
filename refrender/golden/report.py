"""Text the harness prints: a failing case's message and the end-of-session summary.

GOLDEN.md §4.5 and §4.6: the failure message lists the artifact paths, the key
numbers (max |Δ| per channel, how many pixels differ, the first one), how the
golden's provenance differs from this run's, and ends with the commands that
regenerate or accept the case.
"""

from __future__ import annotations


def _shape(record) -> str:
    return "x".join(str(n) for n in record["shape"])


def _image_lines(stats: dict, record: dict) -> list[str]:
    if "shape_mismatch" in stats:
        m = stats["shape_mismatch"]
        return [f"  image: shape {m['actual']} but the golden is {m['expected']}"]
    maxes = " ".join(f"{c}={v}" for c, v in stats["max_abs_diff"].items())
    lines = [f"  image {_shape(record)}: {stats['differing_pixels']} pixels differ "
             f"({stats['differing_percent']} %); max |Δ| {maxes}; rms {stats['rms']}"]
    first = stats.get("first_difference")
    if first:
        lines.append(f"    first at x={first['x']}, row {first['row_from_top']} from the top "
                     f"(GL window y={first['gl_window_y']}): expected {first['expected']}, "
                     f"actual {first['actual']}")
    profile = stats["profile"]
    if profile["mode"] == "threshold":
        lines.append(f"    {stats['failing_pixels']} fail the threshold ({stats['failing_percent']} %), "
                     f"{stats['lenient_pixels']} pass only by position deviation")
    elif profile["mode"] == "fuzzy":
        lines.append(f"    fuzzy score {stats['fuzzy_score']:.6g} (threshold {profile['threshold']})")
    return lines


def _array_lines(name: str, stats: dict, record: dict | None) -> list[str]:
    if "dtype_or_shape_mismatch" in stats:
        m = stats["dtype_or_shape_mismatch"]
        return [f"  array {name}: {m['actual']} but the golden is {m['expected']}"]
    if not stats["differing_values"]:
        return []
    line = (f"  array {name} {record['dtype']} {_shape(record)}: {stats['differing_values']} values "
            f"differ by bits ({stats['differing_percent']} %), max |Δ| {stats['max_abs_diff']:.6g}")
    first = stats["first_difference"]
    lines = [line, f"    first at {first['index']}: expected {first['expected']!r}, actual {first['actual']!r}"]
    if "failing_values" in stats:  # compared under a profile's ULP or integer bound
        worst = f"{stats['max_ulps']} ULPs" if "max_ulps" in stats else f"|Δ| {stats['max_int_diff']}"
        lines.append(f"    {stats['failing_values']} values exceed the profile's bound (worst {worst})")
    return lines


def provenance_line(golden: dict | None, now: dict) -> str:
    golden = golden or {}
    changed = [f"{key} {golden.get(key)} -> {now.get(key)}" for key in sorted(now)
               if golden.get(key) != now.get(key)]
    return "  provenance (golden -> now): " + ("; ".join(changed) if changed else "unchanged")


def failure_message(stats: dict, out_dir: str, regenerate_command, nodeid) -> str:
    case, golden, now = stats["case"], stats["golden"] or {}, stats["now"]
    files = "  ".join(stats["files"])
    accept = f"python -m refrender.golden accept {case}"
    if stats["verdict"] == "missing":
        return "\n".join([
            f"golden case {case} is MISSING (no manifest entry or no golden file)",
            f"  create it:   {regenerate_command('missing', nodeid)}",
            f"  this run's output, to look at first: {out_dir}/  ({files})",
            f"  or accept exactly that output: {accept}",
        ])
    lines = [f"golden case {case} differs from its golden "
             f"({(stats['image'] or {}).get('profile', {}).get('mode', 'exact')} comparison):"]
    lines += [f"  {problem}" for problem in stats["problems"]]
    if stats["image"] is not None:
        lines += _image_lines(stats["image"], golden.get("image"))
    for name, array_stats in stats["arrays"].items():
        lines += _array_lines(name, array_stats, golden.get("arrays", {}).get(name))
    if golden.get("params") != now["params"]:
        lines.append(f"  params: golden {golden.get('params')}, now {now['params']}")
    lines.append(provenance_line(golden.get("provenance"), now["provenance"]))
    lines += [
        f"  artifacts: {out_dir}/  ({files})",
        f"  if the change is intended, regenerate: {regenerate_command('failed', nodeid)}",
        f"  or accept this run's output: {accept}",
        "  then review: git diff tests/golden",
    ]
    return "\n".join(lines)


def session_summary(store, unused: list[str], strict: bool) -> list[tuple[str, str]]:
    """(colour, line) pairs for the terminal summary; empty when there is nothing to say."""
    lines = []
    for title, cases in (("created", store.created), ("rewritten", store.rewritten),
                         ("removed (unused)", store.removed),
                         ("that differ but pass under their tolerance profile", store.tolerated)):
        if cases:
            lines.append(("yellow", f"goldens {title} ({len(cases)}):"))
            lines += [("yellow", f"  {case}") for case in cases]
    if store.created or store.rewritten or store.removed:
        lines.append(("yellow", "review them before committing: git diff tests/golden "
                                "(and git status tests/golden for new files)"))
    if unused:
        colour = "red" if strict else "yellow"
        verdict = "FAILED (--strict-goldens)" if strict else "warning"
        lines.append((colour, f"{verdict}: {len(unused)} golden(s) in the manifest were not checked "
                              "by any test in this full run:"))
        lines += [(colour, f"  {case}") for case in unused]
        lines.append((colour, "  remove them with REFRENDER_UPDATE_GOLDENS=all python -m pytest "
                              "(a full run), or python -m refrender.golden remove CASE"))
    return lines
