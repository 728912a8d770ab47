"""The run report (report.html) and the bench index page, read as text and in a headless browser."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml
from PIL import Image
from typer.testing import CliRunner

from lan2cb.bt import STATUS_COLORS
from lan2cb.cli import app
from lan2cb.errors import Lan2cbError
from lan2cb.runtime.session import read_session
from lan2cb.viz.index import markdown_blocks, write_index
from lan2cb.viz.palette import STATUS_PALETTE
from lan2cb.viz.report import write_report
from lan2cb.viz.report_tree import build_timeline, ids_text

ROOT = Path(__file__).resolve().parent.parent
MISSION = ROOT / "data" / "missions" / "C01_herd_switch_pen"
PAYLOAD = "</pre><script>alert(1)</script>"
REMOTE = re.compile(
    r"""(?:src|href|action)\s*=\s*["']?\s*(?:https?:)?//|url\(\s*["']?\s*(?:https?:)?//""", re.I
)
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


class _Text(HTMLParser):
    """The visible text of a page (entities decoded), whitespace collapsed."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.parts: list[str] = []

    def handle_data(self, data: str) -> None:
        self.parts.append(data)


def page_text(html: str) -> str:
    parser = _Text()
    parser.feed(html)
    return " ".join(" ".join(parser.parts).split())


def norm(text: str) -> str:
    return " ".join(text.split())


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "C01"
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("OPENAI_API_KEY", raising=False)
        mp.delenv("LAN2CB_MODEL", raising=False)
        result = CliRunner().invoke(app, ["run", str(MISSION), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert (out / "replay.gif").is_file()
    return out


@pytest.fixture(scope="module")
def report(run_dir: Path) -> str:
    path = write_report(run_dir)
    assert path == run_dir / "report.html"
    return path.read_text(encoding="utf-8")


def _task_names(run_dir: Path) -> set[str]:
    names: set[str] = set()

    def walk(node: dict) -> None:
        names.add(node["task_name"])
        for child in node.get("children", []):
            walk(child)

    for event in read_session(run_dir / "session.jsonl"):
        if event["event"] == "tree":
            walk(event["tree"])
    return names


def test_report_shows_mission_metrics_tree_and_units(run_dir: Path, report: str) -> None:
    text = page_text(report)
    mission = (run_dir / "mission.yaml").read_text()
    record = json.loads((run_dir / "result.json").read_text())
    assert "Four robots herd all the purple sheep" in mission
    description = norm(yaml.safe_load(mission)["description"])
    assert description in text
    names = _task_names(run_dir)
    assert len(names) >= 4  # both trees: before and after the replan
    for name in names:
        assert norm(name) in text, name
    for value in (record["ticks"], record["llm"]["input_tokens"], record["llm"]["output_tokens"]):
        assert str(value) in text
    assert f"{record['sim_time_s']:g} s" in text
    assert norm(record["verdict"]) in text
    assert "success" in text and "mission_finished" in text
    plan = run_dir / "plan"
    units = [
        p.relative_to(plan).as_posix() for p in [*plan.glob("*.py"), *plan.glob("superseded/*.py")]
    ]
    assert len(units) >= 5  # the final plan's and the superseded units (before the replan)
    assert any(u.startswith("superseded/") for u in units)
    for name in units:
        assert f"plan/{name}" in text
        first_line = (run_dir / "plan" / name).read_text().splitlines()[0]
        assert norm(first_line) in text
    assert text.count("scripted/reference") >= 8  # every LLM exchange is listed
    assert "trigger fired" in text and "replan after node 1" in text
    # the standardised mission's assumptions are listed, as the CLI prints them
    assert record["assumptions"]
    for item in record["assumptions"]:
        assert norm(item) in text
    for fill, stroke in (STATUS_COLORS["Running"], STATUS_COLORS["Success"]):
        assert fill in report and stroke in report


def test_report_is_self_contained(run_dir: Path, report: str) -> None:
    assert REMOTE.search(report) is None
    assert "<script" not in report.lower()
    assert "default-src 'none'" in report  # the CSP forbids fetching anything
    match = re.search(r'src="data:image/gif;base64,([A-Za-z0-9+/=]+)"', report)
    assert match is not None
    assert base64.b64decode(match.group(1)) == (run_dir / "replay.gif").read_bytes()
    assert len(report) < 2_000_000


def test_untrusted_text_is_escaped(run_dir: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad"
    shutil.copytree(run_dir, bad)
    unit = next((bad / "plan").glob("superseded/*node1_execute.py"))
    unit.write_text(unit.read_text() + f"# {PAYLOAD}\n")
    events = list(read_session(bad / "session.jsonl"))
    for event in events:
        if event["event"] == "llm":
            event["response"]["text"] += "<script>alert(2)</script>"
            event["request"]["messages"][-1]["content"] += '<img src=x onerror="alert(3)">'
        if event["event"] == "tree":
            event["tree"]["task_name"] += " <b onclick=alert(4)>x</b>"
    (bad / "session.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    html = write_report(bad).read_text(encoding="utf-8")
    assert "<script" not in html.lower()
    assert "<img src=x" not in html and "<b onclick" not in html
    assert "&lt;/pre&gt;&lt;script&gt;alert(1)&lt;/script&gt;" in html
    text = page_text(html)  # shown as text, not dropped
    for shown in (
        PAYLOAD,
        "<script>alert(2)</script>",
        'onerror="alert(3)"',
        "<b onclick=alert(4)>",
    ):
        assert shown in text


def test_report_has_no_raw_terminal_controls(run_dir: Path, tmp_path: Path) -> None:
    """``cat report.html`` must not drive the terminal: controls from units and LLM text (and a
    unit saved with Windows line ends) are written as visible escapes."""
    bad = tmp_path / "bad"
    shutil.copytree(run_dir, bad)
    unit = next((bad / "plan").glob("*.py"))
    unit.write_bytes(unit.read_text().replace("\n", "\r\n").encode() + b"# \x1b]0;t\x07\r\n")
    events = list(read_session(bad / "session.jsonl"))
    for event in events:
        if event["event"] == "llm":
            event["response"]["text"] += "\x1b[2J\u202eevil\x00"
    events.append({"event": "error", "reason": "bad\x9b", "message": "\u2066x\x1b[31m"})
    (bad / "session.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    html = write_report(bad).read_text(encoding="utf-8")
    raw = sorted(
        {
            hex(ord(c))
            for c in html
            if c not in "\n\t" and (ord(c) < 32 or 0x7F <= ord(c) <= 0x9F or c in "\u202e\u2066")
        }
    )
    assert raw == []
    for shown in (r"\x1b[2J\u202eevil\x00", r"bad\x9b: \u2066x\x1b[31m", r"# \x1b]0;t\x07"):
        assert shown in html


def test_static_picture_without_gif(run_dir: Path, tmp_path: Path) -> None:
    copy = tmp_path / "nogif"
    shutil.copytree(run_dir, copy)
    (copy / "replay.gif").unlink()
    html = write_report(copy).read_text(encoding="utf-8")
    assert "data:image/gif" not in html
    match = re.search(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    assert match is not None
    assert base64.b64decode(match.group(1)).startswith(b"\x89PNG")


def test_partial_run_folder_and_not_a_run_folder(tmp_path: Path) -> None:
    with pytest.raises(Lan2cbError, match="not a run folder"):
        write_report(tmp_path)
    (tmp_path / "result.json").write_text(json.dumps({"mission": "M9", "success": None}))
    html = write_report(tmp_path).read_text(encoding="utf-8")
    assert "M9" in html and "no tree events" in html and "no verdict" in html


@pytest.mark.parametrize(("name", "text", "reason"), [
    ("result.json", '{"a": ' + "1" * 5000 + "}", "not valid JSON"),
    ("result.json", "[" * 100_000 + "]" * 100_000, "not valid JSON"),
    ("mission.yaml", "a: [" + "[" * 500 + "]" * 500 + "]", "not valid YAML"),
])  # fmt: skip
def test_a_damaged_run_folder_is_one_line(tmp_path: Path, name: str, text: str,
                                          reason: str) -> None:  # fmt: skip
    (tmp_path / "session.jsonl").write_text("")
    (tmp_path / "mission.yaml").write_text("id: M9\n")
    (tmp_path / name).write_text(text)
    result = CliRunner().invoke(app, ["render", str(tmp_path), "--no-gif"])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and reason in result.output


def _tree(root_status: str, child: int, status: str, name: str = "root") -> dict:
    leaf = {
        "idx": child,
        "node_type": "Action",
        "action_type": "herd",
        "task_name": f"task {child}",
        "status": status,
        "children": [],
        "robot_ids": [0, 1, 2],
    }
    return {
        "idx": 0,
        "node_type": "Sequence",
        "task_name": name,
        "status": root_status,
        "children": [leaf],
    }


def test_timeline_segments_across_a_replan() -> None:
    events = [
        {"event": "tree", "t": 0.0, "tree": _tree("Idle", 1, "Idle")},
        {"event": "tree", "t": 0.0, "tree": _tree("Running", 1, "Running")},
        {"event": "trigger", "t": 4.0, "node": 1},
        {"event": "tree", "t": 4.0, "tree": _tree("Idle", 2, "Idle", "new root")},
        {"event": "tree", "t": 5.0, "tree": _tree("Running", 2, "Running", "new root")},
        {"event": "tree", "t": 10.0, "tree": _tree("Success", 2, "Success", "new root")},
    ]
    timeline = build_timeline(events, 10.0)
    rows = {r["idx"]: r for r in timeline["rows"]}
    assert [r["idx"] for r in timeline["rows"]] == [0, 1, 2]
    assert [r["depth"] for r in timeline["rows"]] == [0, 1, 1]
    assert rows[0]["task"] == "new root" and rows[0]["was"] == ["root"]
    spans = {
        i: [(s["status"], s["start"], s["end"]) for s in r["segments"]] for i, r in rows.items()
    }
    axis = timeline["axis_s"]
    assert axis > 10.0
    assert spans[1] == [("Running", 0.0, 4.0)]  # gone after the replan
    assert spans[2] == [("Idle", 4.0, 5.0), ("Running", 5.0, 10.0), ("Success", 10.0, axis)]
    assert spans[0] == [
        ("Running", 0.0, 4.0),
        ("Idle", 4.0, 5.0),
        ("Running", 5.0, 10.0),
        ("Success", 10.0, axis),
    ]
    assert rows[1]["marks"][0]["kind"] == "trigger"
    assert rows[1]["segments"][0]["fill"] == STATUS_COLORS["Running"][0]
    assert timeline["end"]["t"] == "10"
    assert [t["t"] for t in timeline["ticks"]] == [
        "0",
        "1",
        "2",
        "3",
        "4",
        "5",
        "6",
        "7",
        "8",
        "9",
        "10",
    ]


def test_report_shows_stopped_nodes(tmp_path: Path) -> None:
    """A node still running when the run ended is "Stopped": its own colour in the legend, the
    timeline, the final statuses and the final tree."""
    fill, stroke = STATUS_PALETTE["Stopped"]
    assert fill not in {f for s, (f, _) in STATUS_COLORS.items() if s != "Stopped"}
    events = [
        {"event": "tree", "t": 0.0, "tree": _tree("Running", 1, "Running")},
        {"event": "tree", "t": 6.0, "tree": _tree("Stopped", 1, "Stopped")},
    ]
    (tmp_path / "session.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    record = {"mission": "S1", "sim_time_s": 6.0, "stop_reason": "max_time",
              "final_statuses": {"0": "Stopped", "1": "Stopped"}}  # fmt: skip
    (tmp_path / "result.json").write_text(json.dumps(record))
    html = write_report(tmp_path).read_text(encoding="utf-8")
    legend = re.search(r'<div class="legend"[^>]*>(.*?)</div>', html, re.S)
    assert legend is not None
    assert re.findall(r">(\w+)</span>", legend.group(1)) == [
        "Idle", "Running", "Success", "Failure", "Stopped",
    ]  # fmt: skip
    assert f"background:{fill};border-color:{stroke}" in legend.group(1)
    assert "still running when the run ended" in legend.group(1)
    assert html.count(f"background:{fill};border-color:{stroke}") >= 1 + 2 + 2 + 2
    assert "1: Stopped" in page_text(html) and "<b>Stopped</b>" in html
    timeline = build_timeline(events, 6.0)
    assert [s["status"] for s in timeline["rows"][1]["segments"]] == ["Running", "Stopped"]
    assert timeline["rows"][1]["segments"][1]["fill"] == fill


def test_report_stage_costs_add_up(run_dir: Path, report: str) -> None:
    """Reference responses are priced per stage as in the total (sum of stages == total)."""
    llm = json.loads((run_dir / "result.json").read_text())["llm"]
    stages = llm["by_stage"]
    assert llm["cost_usd"] > 0 and "gpt-4.1" in llm["cost_basis"]
    assert all(s["cost_usd"] > 0 for s in stages.values()), stages
    assert sum(s["cost_usd"] for s in stages.values()) == pytest.approx(llm["cost_usd"], abs=1e-5)
    for s in stages.values():
        assert f'<td class="num">{s["cost_usd"]:.6g}</td>' in report


def test_ids_text() -> None:
    assert ids_text([0, 1, 2, 3, 7]) == "0–3, 7"
    assert ids_text([2, 1]) == "2, 1"
    assert ids_text([4, 5]) == "4, 5"
    assert ids_text([]) == ""


def test_index_links_runs(run_dir: Path, report: str, tmp_path: Path) -> None:
    empty = tmp_path / "runs" / "failed"
    empty.mkdir(parents=True)
    bench_md = (
        "# Table I\n\n| category | success |\n|---|:-:|\n| C | 1/1 |\n| <b>x</b> | 0/1 |\n\nnote\n"
    )
    out = tmp_path / "bench"
    html = write_index(out, [run_dir, empty], "bench <1>", bench_md).read_text(encoding="utf-8")
    hrefs = re.findall(r'href="([^"]+)"', html)
    assert len(hrefs) == 1 and not hrefs[0].startswith("/")
    assert (out / hrefs[0]).resolve() == (run_dir / "report.html").resolve()
    text = page_text(html)
    llm = json.loads((run_dir / "result.json").read_text())["llm"]
    tokens = (f"~{llm['input_tokens']}", f"~{llm['output_tokens']}", f"{llm['cost_usd']:.4f}")
    for shown in (
        "C01_herd_switch_pen",
        "scripted/reference",
        "success",
        *tokens,
        "failed (no report)",
        "bench <1>",
        "<b>x</b>",
        "1/1",
        "note",
    ):
        assert shown in text, shown
    assert "<b>x</b>" not in html and "<th>category</th>" in html
    assert REMOTE.search(html) is None
    rows_html = write_index(out, [run_dir], "t", [{"category": "C", "success": 1.0}]).read_text()
    assert "<th>category</th><th>success</th>" in rows_html and "<td>1.0</td>" in rows_html


def test_markdown_blocks() -> None:
    blocks = markdown_blocks("## A\n| x | y |\n|--|--|\n| 1 | 2 |\ntext\nmore\n\n| z |\n")
    assert blocks == [
        {"kind": "heading", "text": "A"},
        {"kind": "table", "header": ["x", "y"], "rows": [["1", "2"]]},
        {"kind": "para", "text": "text more"},
        {"kind": "table", "header": ["z"], "rows": []},
    ]


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def _near(image: Image.Image, hex_color: str, tol: int = 6) -> int:
    r0, g0, b0 = (int(hex_color[i : i + 2], 16) for i in (1, 3, 5))
    return sum(
        n
        for n, (r, g, b) in image.getcolors(1 << 20)
        if abs(r - r0) <= tol and abs(g - g0) <= tol and abs(b - b0) <= tol
    )


def test_report_in_a_browser(run_dir: Path, report: str, tmp_path: Path) -> None:
    binary = _chromium()
    if binary is None:
        pytest.skip(
            "no Chromium for the report screenshot: install it with "
            "'sudo apt-get install chromium chromium-driver' (Debian/Ubuntu; .ci/run does this)"
        )
    page = (run_dir / "report.html").as_uri()
    png = tmp_path / "report.png"
    flags = [binary, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}"]
    width, height = 1280, 2800  # tall enough for the Metrics tables and the Gantt chart below
    shot = [f"--screenshot={png}", f"--window-size={width},{height}"]
    done = subprocess.run(
        [*flags, *shot, "--dump-dom", page],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    dom = done.stdout
    if not png.is_file():  # some builds do one of the two per call
        subprocess.run([*flags, *shot, page], capture_output=True, timeout=120, check=False)
    assert png.is_file(), done.stderr[-2000:]
    text = page_text(dom)
    assert "Behavior tree" in text and 'id="timeline"' in dom and 'id="final-tree"' in dom
    for name in _task_names(run_dir):
        assert norm(name) in text
    record = json.loads((run_dir / "result.json").read_text())
    assert str(record["llm"]["input_tokens"]) in text and str(record["ticks"]) in text
    assert "<script" not in dom.lower()
    assert "CPU time per unit" in text and "system-call filter (seccomp)" in text

    image = Image.open(png).convert("RGB")
    assert image.size == (width, height)
    colors = image.getcolors(1 << 20)
    assert colors is not None and len(colors) > 200
    white = sum(n for n, c in colors if min(c) >= 245)
    assert white < 0.9 * width * height
    assert _near(image, STATUS_COLORS["Running"][0]) > 20_000  # the Gantt bars
    assert _near(image, STATUS_COLORS["Success"][0]) > 5_000  # the final tree
    for status in ("Idle", "Failure"):  # the legend
        assert _near(image, STATUS_COLORS[status][0]) > 300


def test_report_lists_rejections_node_failures_and_skipped_steps(
    run_dir: Path, tmp_path: Path
) -> None:
    folder = tmp_path / "events"
    shutil.copytree(run_dir, folder)
    extra = [
        {"event": "rejected", "stage": "code", "unit": "node2.execute", "node": 2,
         "kind": "execute", "cause": "dry_run", "reason": "ZeroDivisionError: division by zero",
         "text": "", "attempt": 0, "max_repairs": 2, "repair": 1},
        {"event": "rejected", "stage": "tree", "unit": None, "node": None, "kind": "reply",
         "cause": "cut_off", "reason": "the reply was cut off", "text": "", "attempt": 0,
         "max_repairs": 2, "repair": 1},
        {"event": "node_failed", "t": 3.5, "node": 2, "task": "x", "unit": "node2.execute",
         "error": "Timeout", "reason": "node2.execute faulted: Timeout: still running"},
        {"event": "skipped", "t": 4.0, "units": ["node3.execute", "mission_finished"],
         "message": "not run: the run is stopping (a stop signal)"},
    ]  # fmt: skip
    with (folder / "session.jsonl").open("a", encoding="utf-8") as log:
        for e in extra:
            log.write(json.dumps(e) + "\n")
    text = page_text(write_report(folder).read_text(encoding="utf-8"))
    assert "code: node2.execute rejected (dry_run): ZeroDivisionError: division by zero" in text
    assert "tree: reply rejected (cut_off): the reply was cut off" in text
    assert "node 2 failed: node2.execute faulted: Timeout: still running" in text
    assert (
        "not run this step: node3.execute, mission_finished (not run: the run is stopping" in text
    )


def _section(html: str, name: str) -> str:
    start = html.index(f'<section id="{name}">')
    return html[start : html.index("</section>", start)]


RAW_JSON = re.compile(r"[\[{]\s*(?:\"|&#34;|&quot;)|(?:\"|&#34;|&quot;)\s*:\s|\[\]|\{\}")


def test_metrics_block_has_tables_not_json(run_dir: Path, report: str) -> None:
    metrics = _section(report, "metrics")
    assert RAW_JSON.search(metrics) is None, RAW_JSON.search(metrics)
    record = json.loads((run_dir / "result.json").read_text())
    times = record["unit_times"]
    assert len(times) >= 5
    # one row per unit, slowest first, times with units and each unit's node
    rows = re.findall(
        r"<tr><th><code>([^<]+)</code>(.*?)</th><td>([\d.]+) (µs|ms|s) CPU", metrics, re.S
    )
    assert [unit for unit, _, _, _ in rows] == sorted(times, key=lambda u: -times[u])
    scale = {"µs": 1e-6, "ms": 1e-3, "s": 1.0}
    for unit, where, number, unit_name in rows:
        assert float(number) * scale[unit_name] == pytest.approx(times[unit], rel=0.01)
        node = re.match(r"node(\d+)\.", unit)
        expected = f"node {node.group(1)}: " if node else "the mission-finish condition"
        assert expected in where, (unit, where)
    text = page_text(metrics)
    assert "CPU time per unit" in text and "total" in text
    assert "herd all sheep into the east pen" in text  # a superseded node's task
    # the sandbox's report with readable labels
    assert "Sandbox" in text
    assert "system-call filter (seccomp)" in text and "resource limits" in text
    assert (
        "address space 1 GiB" in text
        and "none allowed: file writes, core dumps" in text
        and "RLIMIT" not in metrics
    )
    assert "uid_before" not in text and "no_new_privs" not in text
    assert "unit_times" not in text and "unit times" not in text


def test_assumptions_are_shown_once(run_dir: Path, report: str) -> None:
    record = json.loads((run_dir / "result.json").read_text())
    assert record["assumptions"]
    start = report.index('<section id="llm">')  # the LLM exchanges quote the prompts as sent
    page = page_text(report[:start] + report[report.index("</section>", start) :])
    for item in record["assumptions"]:
        assert page.count(norm(item)) == 1, item
    listed = re.search(r'<ul id="assumptions">(.*?)</ul>', report, re.S)
    assert listed is not None
    assert listed.group(1).count("<li>") == len(record["assumptions"])
    assert "assumptions" not in page_text(_section(report, "metrics")).lower()
    mission = _section(report, "mission")
    assert "Tasks:" in mission  # the standardised mission is still there, without the list
    assert f"Assumptions: {len(record['assumptions'])}, listed under Assumptions" in mission


def test_metrics_nested_values_are_tables_and_escaped(run_dir: Path, tmp_path: Path) -> None:
    folder = tmp_path / "nested"
    shutil.copytree(run_dir, folder)
    record = json.loads((folder / "result.json").read_text())
    record["unit_times"] = {
        PAYLOAD: 0.5,
        "node7.execute": {"cpu_s": 0.00025, "wall_s": 1.5, "calls": 12},
        "node1.execute": 2.25,
    }
    record["sandbox"]["warnings"] = [PAYLOAD, "seccomp: 'x' unknown"]
    record["sandbox"]["lib_errors"] = {"geometry<b>": PAYLOAD}
    record["sandbox"]["rlimits"]["RLIMIT_CPU"] = -1
    record["fault_list"] = [
        {"unit": "node2.execute", "node": 2, "kind": "execute", "error": "ValueError",
         "message": PAYLOAD, "t": 1.5, "effect": "node failed"},
    ]  # fmt: skip
    record["custom"] = {"levels": [1, {"deep": PAYLOAD}], "empty": {}, "none": []}
    record["llm"]["rejected_by_cause"] = {"dry_run": 2}
    (folder / "result.json").write_text(json.dumps(record))
    html = write_report(folder).read_text(encoding="utf-8")
    metrics = _section(html, "metrics")
    assert "<script" not in html.lower()
    assert "geometry<b>" not in metrics and "geometry&lt;b&gt;" in metrics
    assert RAW_JSON.search(metrics) is None, RAW_JSON.search(metrics)
    assert "&lt;/pre&gt;&lt;script&gt;alert(1)&lt;/script&gt;" in metrics
    text = page_text(metrics)
    assert text.count(PAYLOAD) == 5  # a unit id, a warning, a library error, a fault, custom
    assert "2.25 s CPU" in text and "500 ms CPU" in text and "250 µs CPU" in text
    assert "1.5 s wall" in text and "12 calls" in text
    units = re.findall(r"<tr><th><code>([^<]+)</code>", metrics)
    assert units[0] == "node1.execute" and units[-1] == "node7.execute"
    assert "CPU time unlimited" in text and "rejected by cause dry_run 2" in text
    assert "custom levels 1 deep" in text and "empty none none none" in text
    assert "fault list" in text and "node failed" in text
