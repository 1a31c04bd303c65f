"""docs/reproduction.md: rendered from the committed results and the papers' claims files, every number
from a JSON key, links real; a malformed claims file is an error naming the file and the claim."""
from __future__ import annotations

import importlib.util
import json
import math
import re
import shutil

import pytest

from experiments import report
from experiments.common import keypath
from experiments.common.output import REPO


def test_committed_report_is_the_render_of_the_committed_results():
    assert report.DEFAULT_OUT.read_text() == report.render(report.DEFAULT_RESULTS)
    assert report.main(["--check"]) == 0


def test_check_fails_in_one_line_when_a_result_changes(tmp_path, capsys):
    results = tmp_path / "results"
    shutil.copytree(report.DEFAULT_RESULTS, results)
    out = tmp_path / "reproduction.md"
    assert report.main(["--results", str(results), "--out", str(out)]) == 0
    assert report.main(["--results", str(results), "--out", str(out), "--check"]) == 0
    f = results / "lawrence1988" / "fig2_2" / "fig2_2.json"
    data = json.loads(f.read_text())
    data["check"]["l(2 tau_o)"] = 0.5
    f.write_text(json.dumps(data))
    capsys.readouterr()
    assert report.main(["--results", str(results), "--out", str(out), "--check"]) == 1
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and "stale" in lines[0]
    assert "0.5000" in report.render(results)


@pytest.mark.parametrize("claim", report.CLAIMS, ids=lambda c: f"{c.paper}:{c.claim[:40]}")
def test_every_number_of_ours_comes_from_an_existing_json_key(claim):
    assert claim.ours, "a row without a measured value"
    for o in claim.ours:
        assert (report.DEFAULT_RESULTS / o.file).is_file(), o.file
        v = o.value(report.DEFAULT_RESULTS)
        assert isinstance(v, bool) or math.isfinite(v)
    assert report._cell(report.render_row(claim, report.DEFAULT_RESULTS)) in report.DEFAULT_OUT.read_text()
    # every placeholder is filled by one value, every value is shown
    assert claim.template.count("{") == len(claim.ours)


@pytest.mark.parametrize("claim", report.CLAIMS, ids=lambda c: f"{c.paper}:{c.claim[:40]}")
def test_every_linked_plot_and_command_exists(claim):
    if claim.plot:
        assert (REPO / claim.plot).is_file(), claim.plot
    prod = report.producer_of(claim)
    if "-m" in prod.command.split():
        assert importlib.util.find_spec(prod.module) is not None, prod.module
    else:
        assert (REPO / prod.module).is_file(), prod.module
    assert claim.paper in report.PAPERS


def test_every_producer_folder_holds_json_and_copied_sources_are_named():
    for p in report.PRODUCERS.values():
        files = list((report.DEFAULT_RESULTS / p.folder).glob("*.json"))
        assert files, f"{p.folder}: no JSON"
        if "-m" in p.command.split():
            assert importlib.util.find_spec(p.module) is not None, p.module
        if p.capture:
            assert importlib.util.find_spec(p.capture.split()[0]) is not None, p.capture
    readme = (report.DEFAULT_RESULTS / "README.md").read_text()
    for p in report.PRODUCERS.values():
        assert p.folder in readme, f"{p.folder} missing from results/README.md"
    assert sum(f.stat().st_size for f in report.DEFAULT_RESULTS.rglob("*.json")) < 2_000_000
    # the scripts also write PNGs, text and bags into --out: only JSON is tracked here
    ignore = (report.DEFAULT_RESULTS / ".gitignore").read_text().split()
    assert ignore[ignore.index("*"):] == ["*", "!*/", "!*.json", "!README.md", "!.gitignore"]


def test_every_paper_has_rows_and_every_result_folder_is_used():
    assert {c.paper for c in report.CLAIMS} == set(report.PAPERS)
    used = {str(report.Path(o.file).parent) for c in report.CLAIMS for o in c.ours}
    assert used <= set(report.PRODUCERS)


DATA = {"rows": [{"case": "a, b", "x": 1.0, "ok": True, "v": None},
                 {"case": "c", "x": -3.0, "ok": False, "v": 0.2},
                 {"case": "c", "x": 2.0, "ok": True, "v": 0.05}],
        "check": {"l(2 tau_o)": 0.61, "k.with.dots": 7}}


def test_key_paths_select_filter_and_quote():
    assert report.resolve(DATA, 'rows[case="a, b"].x') == [1.0]
    assert report.resolve(DATA, "rows[case=c].x") == [-3.0, 2.0]
    assert report.resolve(DATA, "rows[ok=true,case=c].x") == [2.0]
    assert report.resolve(DATA, "rows[v<0.1].x") == [2.0]
    assert report.resolve(DATA, "rows[v>0.1].x") == [-3.0]
    assert report.resolve(DATA, "rows[v=null].x") == [1.0]
    assert report.resolve(DATA, "rows[-1].x") == [2.0]
    assert report.resolve(DATA, "check.l(2 tau_o)") == [0.61]
    assert report.resolve(DATA, 'check["k.with.dots"]') == [7]
    assert report.resolve(DATA, "rows[*].x") == [1.0, -3.0, 2.0]


@pytest.mark.parametrize("path", ["rows[case=z].x", "rows[0].nope", "rows[9].x", "check[0]", "rows[case=c",
                                  "rows[v!=0.2].x", "rows[v<=0.2].x", "rows[case<c].x"])
def test_key_paths_that_do_not_resolve_are_clear_errors(path):
    with pytest.raises(keypath.PathError) as e:
        keypath.resolve(DATA, path)
    assert path in str(e.value)


def test_ours_reduces_scales_and_refuses_ambiguity(tmp_path):
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "r.json").write_text(json.dumps(DATA))
    assert report.Ours("p/r.json", "rows[*].x", "maxabs").value(tmp_path) == 3.0
    assert report.Ours("p/r.json", "rows[*]", "count").value(tmp_path) == 3
    assert report.Ours("p/r.json", "rows[0].x", scale=1e3).value(tmp_path) == 1000.0
    assert report.Ours("p/r.json", "rows[0].ok").value(tmp_path) is True
    for bad in (report.Ours("p/r.json", "rows[case=c].x"),        # two values, no agg
                report.Ours("p/r.json", "rows[0].v"),             # null
                report.Ours("p/r.json", "rows[0].case"),          # a string
                report.Ours("p/r.json", "rows[*].v", "max"),      # a null among them
                report.Ours("p/missing.json", "rows[0].x")):
        with pytest.raises(report.PathError):
            bad.value(tmp_path)


def test_every_markdown_link_of_the_report_resolves():
    text = report.DEFAULT_OUT.read_text()
    links = re.findall(r"\]\(([^)#]+)\)", text)
    assert links
    for link in links:
        assert (report.DEFAULT_OUT.parent / link).is_file(), link


# --- the claims files (experiments/<paper>/claims.yaml) -------------------------------------------
@pytest.mark.parametrize("paper", report.PAPER_ORDER)
def test_every_claims_file_loads_and_each_key_path_resolves_in_its_producers_result(paper):
    f = report.EXPERIMENTS / paper / "claims.yaml"
    name, producers, claims = report.load_claims(f)
    assert name == report.PAPERS[paper] and claims == [c for c in report.CLAIMS if c.paper == paper]
    folders = {p.folder for p in producers}
    assert all(folder.startswith(paper + "/") for folder in folders)
    for c in claims:
        for o in c.ours:
            assert o.file.rsplit("/", 1)[0] in folders, f"{c.claim}: {o.file} is not this paper's result"
            keypath.parse(o.key)
            o.value(report.DEFAULT_RESULTS)      # resolves in the committed result


GOOD = """\
paper: Test 2000
producers:
  - folder: t/a
    command: python -m experiments.t.a --out docs/experiments/results/t/a
claims:
  - claim: "Fig 1: the first"
    paper_says: "1"
    template: "{0:.1f} and {1}"
    file: t/a/a.json
    ours:
      - rows[case=x].v
      - key: rows[*].v
        agg: count
"""


def _claims(tmp_path, text: str):
    f = tmp_path / "t" / "claims.yaml"
    f.parent.mkdir(exist_ok=True)
    f.write_text(text)
    return f


def test_a_claims_file_in_the_schema_loads(tmp_path):
    name, producers, claims = report.load_claims(_claims(tmp_path, GOOD))
    assert name == "Test 2000" and [p.folder for p in producers] == ["t/a"]
    assert claims[0].paper == "t" and claims[0].ours == (report.Ours("t/a/a.json", "rows[case=x].v"),
                                                         report.Ours("t/a/a.json", "rows[*].v", "count"))


@pytest.mark.parametrize("edit, problem", [
    (("    template: \"{0:.1f} and {1}\"\n", ""), "missing template"),
    (("paper_says: \"1\"", "paper_say: \"1\""), "unknown key(s) paper_say"),
    (("rows[case=x].v", "rows[case=x.v"), "bad key path"),
    (("rows[case=x].v", "rows[case!=x].v"), "bad selector"),
    (("{1}", "{1} {2}"), "must use each of {0}..{1} once for the 2 values"),
    (("agg: count", "agg: median"), "agg 'median' is not one of"),
    (("    file: t/a/a.json\n", ""), "no file"),
    (("paper_says: \"1\"", "paper_says: 1"), "paper_says must be a non-empty string"),
    (("      - rows[case=x].v", "      - 3"), "ours[0]: expected a mapping, got int"),
    (("    ours:", "   ours:"), "claims.yaml"),                          # a YAML syntax error: file and line
])
def test_a_malformed_claims_file_is_an_error_naming_file_and_claim(tmp_path, edit, problem):
    old, new = edit
    assert old in GOOD
    f = _claims(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(report.ClaimsError) as e:
        report.load_claims(f)
    msg = str(e.value)
    assert str(f) in msg and problem in msg
    if "claims.yaml" != problem:
        assert "claim 1 ('Fig 1: the first')" in msg


def test_a_value_outside_every_producers_folder_is_an_error(tmp_path):
    _claims(tmp_path, GOOD.replace("file: t/a/a.json", "file: t/b/b.json"))
    with pytest.raises(report.ClaimsError, match=r"t/claims.yaml: claim 1 \('Fig 1: the first'\): t/b/b.json is in no"):
        report.load_all(papers=("t",), root=tmp_path)


def test_a_capture_command_names_its_producer_module(tmp_path):
    f = _claims(tmp_path, GOOD.replace("command: python -m experiments.t.a --out docs/experiments/results/t/a",
                                       "command: python -m experiments.report --capture a"))
    with pytest.raises(report.ClaimsError, match="producer 1 \\('t/a'\\): .* needs capture: MODULE"):
        report.load_claims(f)


# --- the producers the report runs with --capture ----------------------------------------------------
def test_capture_eq22_writes_the_json_the_eq22_row_reads(tmp_path):
    assert sorted(report.CAPTURES) == ["eq22", "routine_timing"]
    assert report.main(["--capture", "eq22", "--results", str(tmp_path)]) == 0
    row = next(c for c in report.CLAIMS if report.producer_of(c).folder == "pfeffer1989/eq22")
    assert report.render_row(row, tmp_path) == report.render_row(row, report.DEFAULT_RESULTS)


def test_routine_timing_json_has_the_keys_the_timing_rows_read(tmp_path):
    from bench import routine_timing       # imported, not exec'd: the bench exposes write_json
    rows = [(name, 1.0, "what") for name in routine_timing.PAPER_US] + [("servo period", 2.0, "what")]
    routine_timing.write_json(rows, tmp_path / "volpe_khosla1993" / "routine_timing", 5, 1)
    committed = json.loads((report.DEFAULT_RESULTS / "volpe_khosla1993" / "routine_timing" /
                            "routine_timing.json").read_text())
    written = json.loads((tmp_path / "volpe_khosla1993" / "routine_timing" / "routine_timing.json").read_text())
    assert list(written) == list(committed) and list(written["rows"][0]) == list(committed["rows"][0])
    for c in report.CLAIMS:
        if report.producer_of(c).folder == "volpe_khosla1993/routine_timing":
            assert all(o.value(tmp_path) in (1.0, 2.0) for o in c.ours), c.claim
