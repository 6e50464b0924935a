"""The check's reports: rows, a text table, Markdown, HTML and JSON."""

from __future__ import annotations

import html
import json
import math

from drillrivet.symbolic.check_eval import branch_text
from drillrivet.symbolic.check_parse import TOL
from drillrivet.symbolic.check_verdicts import CheckResult, FormulaResult

__all__ = ["rows", "text_table", "md_cell", "markdown", "html_report", "as_json"]


def _num(x: float | None, unit: str) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    if unit == "rad":
        return f"{x:.3g} rad ({math.degrees(x):.4g} deg)"
    return f"{x:.3g} {unit}" if unit != "1" else f"{x:.3g}"


def _verdict_text(r: FormulaResult) -> str:
    if r.verdict == "holds":
        return f"holds ({r.method})"
    if r.verdict == "holds on a subset":
        return f"holds on a subset: {r.subset}"
    return "fails"


def _cex_text(r: FormulaResult) -> str:
    c = r.counterexample
    if not c:
        return ""
    if "point" not in c:        # a robot: the pose's position and the joint values it is FK of
        p = ", ".join(f"{v:.3f}" for v in c["position"])
        q = ", ".join(f"{v:.4f}" for v in c["joints_deg"].values())
        b = tuple(c["branch"])
        return f"t = ({p}) mm, FK of q = ({q}) deg, branch {branch_text(b)}"
    p = ", ".join(f"{v:.3f}" for v in c["point"])
    o = ", ".join(f"{v:.4f}" for v in c["normal"])
    return f"P = ({p}), O = ({o}), branch {c['branch']:+d}"


def _example_text(r: FormulaResult) -> str:
    if not r.example:
        return ""
    p, d = r.example
    if r.unit == "rad":
        p, d, u = math.degrees(p), math.degrees(d), " deg"
        fmt = "{:.4f}"
    else:
        fmt, u = ("{:.3f}", " mm") if r.unit == "mm" else ("{:.6f}", "")
    ps = fmt.format(p) if math.isfinite(p) else "undefined"
    return f"{ps} / {fmt.format(d)}{u}"


def rows(result: CheckResult) -> list[dict[str, str]]:
    """One row per formula: id, target, printed, verdict, max |diff|, counterexample, diagnosis."""
    out = []
    for r in result.results:
        f = r.formula
        out.append({"id": f.id, "checks": f.target, "printed": f.printed,
                    "verdict": _verdict_text(r),
                    "max |diff|": _num(r.max_abs_diff, r.unit) if r.verdict != "holds" else
                    f"<= {TOL:g}" if r.method == "numeric" else "0",
                    "example (printed / derived)": _example_text(r),
                    "counterexample": _cex_text(r), "diagnosis": r.diagnosis or ""})
    return out


def text_table(result: CheckResult) -> str:
    if result.kind == "robot":
        lines = [f"robot: {result.machine}; {result.samples} targets: FK images of random joint values "
                 "within the limits, every branch exact"]
    else:
        lines = [f"machine: {result.machine}; {result.samples} reachable targets + {result.samples} "
                 f"over the sphere of normals{' + the example' if result.has_example else ''}"]
    for row in rows(result):
        lines.append(f"{row['id']:34s} {row['checks']:20s} {row['verdict']:28s} {row['max |diff|']}")
        if row["diagnosis"]:
            lines.append(f"{'':34s} diagnosis: {row['diagnosis']}")
        if row["counterexample"]:
            lines.append(f"{'':34s} counterexample: {row['counterexample']}")
    n = len(result.results)
    k = sum(r.verdict == "holds" for r in result.results)
    f = sum(r.verdict == "fails" for r in result.results)
    lines.append(f"{k} of {n} formulas hold, {f} fail, {n - k - f} hold on a subset")
    return "\n".join(lines) + "\n"


def md_cell(s: str) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def markdown(result: CheckResult, *, title: str | None = None, preamble: str = "") -> str:
    """The check as a Markdown document: every formula, then the text misprints (data)."""
    lines = [f"# {title or result.title or 'Printed formulas checked against the derivation'}", ""]
    if preamble:
        lines += [preamble, ""]
    lines += ["| # | formula | checks | as printed | verdict | max \\|diff\\| | at the example (printed / derived) "
              "| counterexample | diagnosis |",
              "|---|---|---|---|---|---|---|---|---|"]
    for i, (row, r) in enumerate(zip(rows(result), result.results), 1):
        printed = f"`{md_cell(r.formula.printed)}`"
        if r.formula.text:
            printed = f"{md_cell(r.formula.text)}<br>{printed}"
        lines.append(f"| {i} | {md_cell(row['id'])} | {row['checks']} | {printed} | {row['verdict']} | "
                     f"{row['max |diff|']} | {row['example (printed / derived)']} | {md_cell(row['counterexample'])} | "
                     f"{md_cell(row['diagnosis'])} |")
    wrong = [r for r in result.results if r.verdict != "holds"]
    if wrong:
        lines += ["", "Corrections (the derived formula, geometry as numbers, on the formula's branch):", "",
                  "| formula | erratum | derived |", "|---|---|---|"]
        for r in wrong:
            lines.append(f"| {md_cell(r.formula.id)} | {md_cell(r.formula.erratum or '')} | `{md_cell(r.reference)}` |")
    if result.text_errata:
        lines += ["", "Misprints of the text (the checker cannot express them; kept as data):", "",
                  "| where | as printed | corrected |", "|---|---|---|"]
        lines += [f"| {md_cell(t['where'])} | {md_cell(t['printed'])} | {md_cell(t['corrected'])} |"
                  for t in result.text_errata]
    return "\n".join(lines) + "\n"


def html_report(result: CheckResult, *, title: str | None = None) -> str:
    """A self-contained HTML page of the check."""
    t = html.escape(title or result.title or "Printed formulas checked against the derivation")
    head = ["#", "formula", "checks", "as printed", "verdict", "max |diff|", "at the example (printed / derived)",
            "counterexample", "diagnosis"]
    colour = {"holds": "#e6f4e6", "holds on a subset": "#fff5d6", "fails": "#fbe3e3"}
    body = []
    for i, (row, r) in enumerate(zip(rows(result), result.results), 1):
        cells = [str(i), row["id"], row["checks"], row["printed"], row["verdict"], row["max |diff|"],
                 row["example (printed / derived)"], row["counterexample"], row["diagnosis"]]
        tds = [html.escape(c) for c in cells]
        tds[3] = (html.escape(r.formula.text) + "<br>" if r.formula.text else "") + f"<code>{tds[3]}</code>"
        body.append(f'<tr style="background:{colour[r.verdict]}">' + "".join(f"<td>{c}</td>" for c in tds) + "</tr>")
    text = ""
    if result.text_errata:
        text = ("<h2>Misprints of the text</h2><table><tr><th>where</th><th>as printed</th>"
                "<th>corrected</th></tr>" + "".join(
                    f"<tr><td>{html.escape(x['where'])}</td><td>{html.escape(x['printed'])}</td>"
                    f"<td>{html.escape(x['corrected'])}</td></tr>" for x in result.text_errata) + "</table>")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>" + t + "</title><style>"
            "body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;font-size:13px}"
            "td,th{border:1px solid #bbb;padding:4px 6px;vertical-align:top}code{font-size:12px}"
            "</style></head><body><h1>" + t + "</h1><p>machine: " + html.escape(result.machine) +
            "</p><table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>" +
            "".join(body) + "</table>" + text + "</body></html>\n")


def as_json(result: CheckResult) -> str:
    return json.dumps(result.as_dict(), indent=2)
