"""Text the harness prints: a failing case's message and the end-of-session summary.

The failure message lists the artifact paths, the key numbers (max |Δ| per
channel, how many pixels differ, the first one), how the golden's provenance
differs from this run's, and ends with the commands that regenerate or accept the
case (commands.py writes them for the user's folder). A corrupt golden (its manifest
entry or files cannot be read) gets the files, the regenerate command and the git
command that restores the committed golden. A GPU port's run (a tolerance
profile) gets no such commands: its output never becomes a golden.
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


def provenance_line(golden: dict | None, now: dict, label: str = "golden -> now") -> str:
    golden, now = golden or {}, now or {}
    changed = [f"{key} {golden.get(key)} -> {now.get(key)}" for key in sorted(now)
               if golden.get(key) != now.get(key)]
    return f"  provenance ({label}): " + ("; ".join(changed) if changed else "unchanged")


PORT_RUN = ("  this output comes from a run under a tolerance profile (a GPU port's run): fix the port, "
            "or the profile with a reason; goldens come only from exact runs of the CPU reference")


def failure_message(stats: dict, out_dir: str, commands, nodeid) -> str:
    case, golden, now = stats["case"], stats["golden"] or {}, stats["now"]
    files = "  ".join(stats["files"])
    reference = stats["run"]["reference"]
    accept = commands.cli("accept", case)
    if stats["verdict"] == "missing":
        lines = [f"golden case {case} is MISSING (no manifest entry or no golden file)",
                 f"  create it from the CPU reference: {commands.pytest('missing', nodeid)}",
                 f"  this run's output, to look at first: {out_dir}/  ({files})"]
        lines.append(f"  or accept exactly that output: {accept}" if reference else PORT_RUN)
        return "\n".join(lines)
    if stats["verdict"] == "corrupt":
        lines = [f"golden case {case} is CORRUPT: its golden cannot be read as the manifest says"]
        lines += [f"  {problem}" for problem in stats["problems"]]
        lines.append(f"  this run's output: {out_dir}/  ({files})")
        if not reference:
            return "\n".join(lines + [PORT_RUN])
        lines.append(f"  regenerate it from the CPU reference: {commands.pytest('failed', nodeid)}")
        if stats["golden"]:  # the entry is whole: the files are what is damaged
            lines.append(f"  or restore the committed files: {commands.restore(case)}")
        return "\n".join(lines + [f"  or accept this run's output: {accept}"])
    lines = [f"golden case {case} differs from its golden ({stats['run']['profile']['mode']} comparison):"]
    lines += [f"  {problem}" for problem in stats["problems"]]
    if stats["image"] is not None:
        lines += _image_lines(stats["image"], golden.get("image"))
    for name, array_stats in stats["arrays"].items():
        lines += _array_lines(name, array_stats, golden.get("arrays", {}).get(name))
    if golden.get("params") != now["params"]:
        lines.append(f"  params: golden {golden.get('params')}, now {now['params']}")
    lines.append(provenance_line(golden.get("provenance"), now["provenance"]))
    lines.append(f"  artifacts: {out_dir}/  ({files})")
    if not reference:
        return "\n".join(lines + [PORT_RUN])
    return "\n".join(lines + [
        f"  if the change is intended, regenerate: {commands.pytest('failed', nodeid)}",
        f"  or accept this run's output: {accept}",
        f"  then review: {commands.review()}",
    ])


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
        lines.append(("yellow", f"review them before committing: {store.commands.review()}"))
    if unused:
        colour = "red" if strict else "yellow"
        verdict = "FAILED (--strict-goldens)" if strict else "warning"
        lines.append((colour, f"{verdict}: {len(unused)} golden(s) in the manifest were not checked "
                              "by any test in this full run:"))
        lines += [(colour, f"  {case}") for case in unused]
        lines.append((colour, f"  remove them with {store.commands.pytest('all')} (a full run), "
                              f"or {store.commands.cli('remove', 'CASE')}"))
    return lines
