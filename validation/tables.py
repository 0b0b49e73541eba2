"""The report's tables and sentences, from the JSON results (no plotting, no files)."""

# column key, header, format, which value is best ("min", "max", "absmin", None)
COLUMNS = (
    ("seconds", "time s", "{:.2f}", "min"),
    ("vertices", "vertices", "{:,}", None),
    ("cells", "cells", "{:,}", None),
    ("q_min", "q min", "{:.3f}", "max"),
    ("q_p1", "q p1", "{:.3f}", "max"),
    ("q_mean", "q mean", "{:.3f}", "max"),
    ("eta_mean", "η mean", "{:.3f}", "max"),
    ("dihedral_min", "dihedral min °", "{:.1f}", "max"),
    ("dihedral_max", "dihedral max °", "{:.1f}", "min"),
    ("below_10", "cells < 10°", "{:,}", "min"),
    ("volume_error", "volume error", "{:+.2e}", "absmin"),
    ("hausdorff", "Hausdorff", "{:.2e}", "min"),
)
NAMES = {k: header for k, header, _, _ in COLUMNS}


def _formatted(row, key, fmt):
    if row.get("status") != "ok":
        return "—"
    v = row.get(key)
    if key == "cells" and row.get("cells_ratio") is not None and row["tool"] != "ndmesh":
        return f"{v:,} ({row['cells_ratio'] - 1:+.0%})"
    return "0" if v == 0 and "e" in fmt else fmt.format(v)


def _shown(row, key, fmt):
    """The value as displayed (rounded), so that ties in the table are ties here."""
    return float(_formatted(row, key, fmt).split(" ")[0].replace(",", ""))


def best_values(rows):
    """The best displayed value of each ranked column over the rows that succeeded."""
    ok = [r for r in rows if r.get("status") == "ok"]
    best = {}
    for key, _, fmt, rule in COLUMNS:
        if rule is None or not ok:
            continue
        shown = [_shown(r, key, fmt) for r in ok]
        best[key] = {"min": min(shown), "max": max(shown), "absmin": min(shown, key=abs)}[rule]
    return best


def _is_best(row, key, fmt, best):
    if row.get("status") != "ok" or key not in best:
        return False
    return _shown(row, key, fmt) == best[key]


def case_table(case):
    """The markdown table of one case, best value per column in bold."""
    rows, best = case["rows"], best_values(case["rows"])
    head = ["tool", *(h for _, h, _, _ in COLUMNS), "status"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = []
        for key, _, fmt, _ in COLUMNS:
            text = _formatted(r, key, fmt)
            cells.append(f"**{text}**" if _is_best(r, key, fmt, best) else text)
        status = "ok" if r["status"] == "ok" else (r["reason"] if r["status"] == "not installed" else f"failed: {r['reason']}")
        lines.append("| " + " | ".join([r["label"], *cells, status.replace("|", "/")]) + " |")
    return "\n".join(lines)


def verdict(case):
    """Plain sentences: where ndmesh wins and, column by column, where it does not."""
    rows = case["rows"]
    nd = next((r for r in rows if r["tool"] == "ndmesh"), None)
    peers = [r for r in rows if r["tool"] != "ndmesh" and r["status"] == "ok"]
    if nd is None or nd["status"] != "ok":
        return [f"ndmesh failed on this case ({nd['reason'] if nd else 'not run'}); no comparison."]
    if not peers:
        return ["No other tool produced a mesh for this case; ndmesh's numbers stand alone."]
    best = best_values(rows)
    won, lost = [], []
    for key, header, fmt, rule in COLUMNS:
        if rule is None:
            continue
        if _is_best(nd, key, fmt, best):
            won.append(header)
            continue
        winner = next(r for r in peers if _is_best(r, key, fmt, best))
        lost.append(f"ndmesh does not win **{header}**: {winner['label']} has {_formatted(winner, key, fmt)}, ndmesh {_formatted(nd, key, fmt)}.")
    out = [f"ndmesh is best (or tied) in: {', '.join(won) if won else 'no column'}."]
    return out + [f"- {line}" for line in lost]


def losses(results):
    """Column header -> the cases (with the winner) where ndmesh is not the best."""
    out = {}
    for case in results["cases"]:
        rows = case["rows"]
        nd = next((r for r in rows if r["tool"] == "ndmesh"), None)
        if nd is None or nd["status"] != "ok":
            out.setdefault("meshing", []).append(f"{case['name']} (ndmesh failed: {nd['reason'] if nd else 'not run'})")
            continue
        best = best_values(rows)
        for key, header, fmt, rule in COLUMNS:
            if rule is not None and not _is_best(nd, key, fmt, best):
                winner = next(r for r in rows if _is_best(r, key, fmt, best))
                out.setdefault(header, []).append(f"{case['name']} ({winner['label']})")
    return {k: "; ".join(v) for k, v in out.items()}


def headline(results, dim):
    """The headline table of the ``dim``-D cases: min dihedral, mean q and time of every tool."""
    chosen = [c for c in results["cases"] if c["dim"] == dim]
    tools, labels = [], {}
    for case in chosen:
        for r in case["rows"]:
            if r["tool"] not in labels:
                tools.append(r["tool"])
                labels[r["tool"]] = r["label"]
    if not chosen:
        return ""
    lines = ["| case | " + " | ".join(labels[t] for t in tools) + " |", "|---|" + "---|" * len(tools)]
    for case in chosen:
        by_tool = {r["tool"]: r for r in case["rows"]}
        cells = []
        for t in tools:
            r = by_tool.get(t)
            if r is None:
                cells.append("")
            elif r["status"] != "ok":
                cells.append(r["status"])
            else:
                cells.append(f"{r['dihedral_min']:.1f}°, {r['q_mean']:.3f} ({r['seconds']:.1f} s)")
        lines.append(f"| {case['title']} ({case['target_cells']:,} cells) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _short(value):
    return f"{value:.4g}" if isinstance(value, float) else value


def options_lines(case):
    """Bullet lines: the input surface, and every option and calibration run of each tool."""
    lines = []
    if case.get("surface"):
        s = case["surface"]
        lines.append(
            f"- input surface (TetGen, pytetwild): {s['options'].get('source')}; {s['vertices']:,} vertices, "
            f"{s['triangles']:,} triangles, enclosed volume {s['enclosed_volume']:.6g} (exact {case['exact_volume']:.6g})"
        )
    for r in case["rows"]:
        runs = "; ".join(
            f"{r.get('parameter', 'value')}={run['value']:.4g} → " + (f"{run['cells']:,} cells" if "cells" in run else run["error"])
            for run in r.get("runs", [])
        )
        opts = ", ".join(f"{k}={_short(v)}" for k, v in r.get("options", {}).items())
        lines.append(f"- {r['label']}: {opts or r.get('reason', '')}" + (f" — runs: {runs}" if runs else ""))
        notes = r.get("info", {}).get("warnings")
        if notes:
            lines.append(f"  - warnings: {'; '.join(notes)}")
    return lines
