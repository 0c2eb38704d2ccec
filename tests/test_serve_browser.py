"""The explorer in a real browser: headless Chromium (Debian's ``chromium``, driven by Playwright) against a
server started here on a free loopback port. Each page is loaded, its inputs changed, and the numbers it shows
checked against the API's answer and the CLI's ``--json``; a flag must appear for an input past breakdown and
outside the calibrated range, and a bad field's one-line message next to that field. A screenshot of each page
is saved in ``tests/output/`` (git-ignored). Without Chromium these tests are skipped, and say why."""

from __future__ import annotations

import json
import shutil
import socket
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
if CHROMIUM is None:
    pytest.skip("no Chromium on this machine (Debian: apt-get install chromium); the browser tests need it",
                allow_module_level=True)
playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install playwright)")
uvicorn = pytest.importorskip("uvicorn")

from softbot.interfaces.cli.main import main  # noqa: E402
from softbot.interfaces.serve.app import create_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
SHOTS = ROOT / "tests" / "output"
# as root, in a machine with no network: no sandbox, no GPU, and none of Chromium's own connections
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def server():
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    srv = uvicorn.Server(uvicorn.Config(create_app([EXAMPLES], warm=False), log_level="warning"))
    thread = threading.Thread(target=srv.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    t = time.monotonic()
    while not srv.started and time.monotonic() - t < 30:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    srv.should_exit = True
    thread.join(10)


@pytest.fixture(scope="module")
def browser():
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)  # Playwright gives it a new empty profile
        yield b
        b.close()


@pytest.fixture()
def page(browser, server):
    pg = browser.new_page(viewport={"width": 1400, "height": 1000})
    outside: list[str] = []
    errors: list[str] = []
    # nothing may be loaded from outside this machine
    pg.on("request", lambda r: None if r.url.startswith(server) else outside.append(r.url))
    pg.on("pageerror", lambda e: errors.append(str(e)))
    yield pg
    pg.close()
    assert outside == [], f"the page asked outside the machine: {outside}"
    assert errors == [], f"JavaScript errors: {errors}"


def settled(pg, timeout: float = 120.0, state: tuple[str, ...] = ("ready", "error")) -> str:
    pg.wait_for_function(f"{json.dumps(list(state))}.includes(document.body.dataset.state)", timeout=timeout * 1e3)
    return pg.evaluate("document.body.dataset.state")


def shot(pg, name: str) -> Path:
    SHOTS.mkdir(parents=True, exist_ok=True)
    path = SHOTS / f"{name}.png"
    pg.screenshot(path=str(path), full_page=True)
    print(f"screenshot: {path}")
    return path


def cli_json(capsys, argv: list[str]) -> dict:
    capsys.readouterr()
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def shown(v: float, digits: int = 4) -> str:
    """A number as the page shows it (softbot.fmt: 4 significant digits, no trailing zeros)."""
    return repr(float(f"{v:.{digits}g}")).removesuffix(".0")


def test_chain_page_shows_the_cli_numbers_and_flags(page, server, capsys):
    page.goto(f"{server}/chain")
    assert settled(page) == "ready"
    page.locator("#voltage").fill("1.5")  # the slider
    page.wait_for_function("window.lastFields && window.lastFields.voltage === '1.5kV' && "
                           "document.body.dataset.state === 'ready'", timeout=60e3)
    fields = page.evaluate("window.lastFields")
    a = page.evaluate("window.lastAnswer")
    cli = cli_json(capsys, ["chain", "--ids", fields["ids"], "--phi", fields["phi"], "--voltage", fields["voltage"],
                            "--load", fields["load"]])
    assert a == cli  # what the page drew is the CLI's answer
    assert page.locator("#total").inner_text() == shown(cli["total_theta_deg"][-1])
    assert page.locator("#tip").inner_text() == ", ".join(shown(x) for x in cli["tip_position_mm"][-1])
    thetas = page.locator("#per-block td.theta").all_inner_texts()
    assert thetas == [shown(t) for t in cli["theta_deg"][-1]]
    assert page.locator("#stable").inner_text() == "yes"
    assert page.locator("#flags li.none").count() == 1  # inside the validity: it says so
    ms = float(page.evaluate("document.body.dataset.roundtripMs"))
    print(f"chain answer round trip in the browser (warm): {ms:.1f} ms")
    shot(page, "chain")
    # past breakdown and past the calibrated voltage: both flags, beside the numbers and in the list
    page.locator("#voltage").fill("3.5")
    page.wait_for_function("window.lastFields.voltage === '3.5kV' && document.body.dataset.state === 'ready'",
                           timeout=60e3)
    listed = page.locator("#flags li").evaluate_all("els => els.map(e => e.dataset.flag)")
    assert {"above_breakdown", "voltage_above_calibrated"} <= set(listed)
    assert page.locator("#per-block [data-flag=above_breakdown]").count() >= 1
    assert page.locator("#voltage-flags [data-flag=voltage_above_calibrated]").count() == 1
    # each flag's numbers in the unit the CLI's flag line uses, not SI: 3.5 kV against 2.8 kV, V/µm for a field
    a = page.evaluate("window.lastAnswer")
    bd = next(f for f in a["flags"] if f["name"] == "above_breakdown")
    assert page.locator("#voltage-flags [data-flag=voltage_above_calibrated]").inner_text() == \
        "⚑ voltage_above_calibrated: 3.5 kV (limit 2.8 kV)"
    assert page.locator("#field-flags [data-flag=above_breakdown]").inner_text() == \
        f"⚑ above_breakdown: {shown(bd['value'] * 1e-6)} V/µm (limit 80 V/µm)"
    listed = page.locator("#flags li[data-flag=above_breakdown]").inner_text()
    assert "against 80 V/µm" in listed
    # its reason in the same unit as its numbers, not SI (the answer's value and limit stay SI)
    assert f"film_field = {shown(bd['value'] * 1e-6)} V/µm, must be <= breakdown_field = 80 V/µm" in listed
    assert "V/m" not in listed.replace("V/µm", "")
    shot(page, "chain-flags")


def test_chain_page_flags_a_chain_past_its_snap_through_unstable(page, server):
    """One block under a 0.5 N tip load (thin film, eps_r = 10: test_serve's SNAP) snaps through on its ramp:
    at a slider voltage past the fold the page says unstable, with the fold's voltage from the ramp's answer."""
    page.goto(f"{server}/chain")
    settled(page)
    # every field typed at once, then one input event: one ramp and one slider answer, not one per field
    page.evaluate("""() => {
      const rows = document.querySelectorAll('#blocks tbody tr');
      rows[2].remove(); rows[1].remove();
      const set = (el, v) => { el.value = v; };
      set(rows[0].querySelector('input.id'), '');
      set(rows[0].querySelector('input.D'), '0.31mm');
      set(rows[0].querySelector('input.L'), '20mm');
      set(rows[0].querySelector('input.lambda1'), '1.5');
      set(document.getElementById('load'), '0.5N');
      set(document.getElementById('set'), 't0=20um, eps_r=10');
      set(document.getElementById('ramp'), '0:2:0.1kV');
      set(document.getElementById('voltage'), '1.5');
      document.getElementById('load').dispatchEvent(new Event('input'));
    }""")
    page.wait_for_function("window.lastCurveFields && window.lastCurveFields.load === '0.5N' && "
                           "window.lastCurveFields.set.length === 2 && window.lastFields.voltage === '1.5kV' && "
                           "window.lastFields.load === '0.5N' && document.body.dataset.state === 'ready'",
                           timeout=120e3)
    lost = page.evaluate("window.lastCurve.instability_voltage_kV")
    assert lost is not None and lost < 1.5
    assert page.locator("#stable").inner_text() == "no"
    badge = page.locator("#stable-flags [data-flag=unstable]")
    assert badge.count() == 1 and f"lost its equilibrium at {shown(lost)} kV" in badge.inner_text()
    assert page.locator("#instability").inner_text() == shown(lost)
    shot(page, "chain-unstable")
    page.locator("#voltage").fill("0.5")  # below the fold: on the followed branch, stable, no badge
    page.wait_for_function("window.lastFields.voltage === '0.5kV' && document.body.dataset.state === 'ready'",
                           timeout=60e3)
    assert page.locator("#stable").inner_text() == "yes"
    assert page.locator("#stable-flags [data-flag=unstable]").count() == 0


def test_chain_page_bad_field_shows_the_cli_line_beside_it(page, server, capsys):
    page.goto(f"{server}/chain")
    settled(page)
    page.locator("#blocks tbody tr").nth(1).locator("input.id").fill("99")
    assert settled(page, state=("error",)) == "error"
    capsys.readouterr()
    assert main(["chain", "--ids", "63,99,4"]) == 2
    line = capsys.readouterr().err.strip()
    slot = page.locator(".field-error[data-fields~='--ids']")
    assert slot.is_visible() and slot.inner_text() == line
    bad = page.locator("input.bad")
    assert bad.count() == 1 and bad.input_value() == "99"  # the wrong ID itself is marked
    shot(page, "chain-bad-field")


def test_chain_page_empty_block_refusal_marks_the_input_it_names(page, server, capsys, tmp_path):
    """A block left empty (no ID, no D, L, λ1) is refused on blocks.1.D (missing), quoting no input's value: the
    second row's D is marked, the input the refusal names: not a guess (the first ID, 63, which is fine), nor
    another row's, nor φ's."""
    page.goto(f"{server}/chain")
    settled(page)
    page.locator("#blocks tbody tr").nth(1).locator("input.id").fill("")
    assert settled(page, state=("error",)) == "error"
    chain = tmp_path / "empty_block.toml"  # the chain the page sends, as a file: its blocks are not all IDs
    chain.write_text('kind = "chain"\nname = "empty block"\nblocks = [63, {}, 4]\n')
    capsys.readouterr()
    assert main(["chain", str(chain)]) == 2
    line = capsys.readouterr().err.strip()
    assert "blocks.1.D: missing" in line
    slot = page.locator(".field-error[data-fields~='--ids']")
    assert slot.is_visible() and slot.inner_text() == line
    marked = page.locator("#blocks tbody tr").evaluate_all(
        "trs => trs.flatMap((tr, k) => [...tr.querySelectorAll('input.bad')].map(i => [k, i.className]))")
    assert marked == [[1, "D bad"]] and page.locator("input.bad").count() == 1
    shot(page, "chain-empty-block")


def test_chain_page_refusal_naming_a_row_marks_that_row_only(page, server, capsys, tmp_path):
    """A refusal that names one block of the chain (the robot file's place, counted from 0 as its list is:
    'blocks.1.L' is the table's second row, #2) marks that row's inputs, no other row's: the column it names
    where it names one (L missing), else the row's ID and D, L, λ1 (a block that is neither an ID nor D, L, λ1)."""
    page.goto(f"{server}/chain")
    settled(page)

    def rows(values: dict[int, dict[str, str]]) -> None:  # every input typed, then one input event
        page.evaluate("""(values) => {
          const rows = document.querySelectorAll('#blocks tbody tr');
          for (const [k, v] of Object.entries(values))
            for (const [c, x] of Object.entries(v)) rows[k].querySelector('input.' + c).value = x;
          rows[0].querySelector('input.id').dispatchEvent(new Event('input'));
        }""", {str(k): v for k, v in values.items()})

    def marked() -> list[list]:
        return page.locator("#blocks tbody tr").evaluate_all(
            "trs => trs.flatMap((tr, k) => [...tr.querySelectorAll('input.bad')].map(i => "
            "[k, i.className.replace(' bad', '')]))")

    def cli_line(blocks: str) -> str:
        chain = tmp_path / "chain.toml"  # the chain the page sends, as a file: its blocks are not all IDs
        chain.write_text(f'kind = "chain"\nname = "explorer chain"\nblocks = {blocks}\n')
        capsys.readouterr()
        assert main(["chain", str(chain)]) == 2
        return capsys.readouterr().err.strip()

    rows({1: {"id": "", "D": "0.31mm", "L": "", "lambda1": "1.5"}})
    assert settled(page, state=("error",)) == "error"
    line = cli_line('[63, {D = "0.31mm", lambda1 = "1.5"}, 4]')
    assert "blocks.1.L: missing" in line
    slot = page.locator(".field-error[data-fields~='--ids']")
    assert slot.is_visible() and slot.inner_text() == line
    assert marked() == [[1, "L"]]  # the second row's L: not the first row's, nor the third's
    shot(page, "chain-row-refused")

    rows({0: {"id": "", "D": "0.31mm", "L": "20mm", "lambda1": "1.5"}, 1: {"id": "x", "D": "", "L": "", "lambda1": ""}})
    page.wait_for_function("document.getElementById('error').textContent.includes('blocks.1:')", timeout=60e3)
    assert settled(page, state=("error",)) == "error"
    # the server's own line (answers.chain_document: the CLI reads a TOML "x" as a wrong integer instead)
    assert slot.inner_text() == "softbot chain: error: blocks.1: a design ID or {D, L, lambda1}"
    assert marked() == [[1, "id"], [1, "D"], [1, "L"], [1, "lambda1"]]  # the named row's, quoting none


def test_frame_page_shows_the_cli_modes_and_response(page, server, capsys):
    page.goto(f"{server}/frame")
    assert settled(page) == "ready"
    page.locator("#payload").fill("6")
    page.wait_for_function("window.lastFields && window.lastFields.set.includes('payload=6g') && "
                           "document.body.dataset.state === 'ready'", timeout=60e3)
    a = page.evaluate("window.lastAnswer")
    robot = str(EXAMPLES / "bristle_robot.toml")
    modes = cli_json(capsys, ["modes", robot, "--n", "4", "--set", "payload=6g"])
    response = cli_json(capsys, ["response", robot, "--set", "payload=6g"])
    assert a["modes"] == modes and a["response"] == response
    assert page.locator("#modes td.freq").all_inner_texts() == [shown(f) for f in modes["frequencies_hz"]]
    assert page.locator("#peak-speed").inner_text() == shown(response["peak"]["speed_m_s"] * 1e3)
    for f in response["flags"]:  # every flag of the response beside its speed
        assert page.locator(f"#peak-flags [data-flag='{f['name']}']").count() == 1
    shot(page, "frame")


def test_frame_page_walks_the_speed_curve_over_the_estimate(page, server):
    """A frame robot that walks: the gait engine's speed curve (a walk job, /api/jobs/walk) is drawn over the
    response's estimate v = δx·f; the drawn points are the job's answer (itself the CLI's: test_serve)."""
    page.goto(f"{server}/frame")
    assert settled(page) == "ready"
    assert page.locator("#walking").is_visible()  # bristle_robot.toml has a [walk] table
    page.locator("#walk-freq").fill("20,25Hz")
    page.locator("#walk-cycles").fill("4")
    page.locator("#walk-steps").fill("60")
    page.locator("#walk-go").click()
    page.wait_for_function("['done', 'failed'].includes(document.body.dataset.walk)", timeout=120e3)
    assert page.evaluate("document.body.dataset.walk") == "done"
    walked = page.evaluate("window.lastWalk")
    assert walked["freq_hz"] == [20.0, 25.0]
    drawn = page.evaluate("document.getElementById('speed').data.find(t => t.name.startsWith('walked'))")
    assert drawn["x"] == walked["freq_hz"] and drawn["y"] == walked["speed_mm_s"]
    for f in walked["flags"]:  # the walked curve's flags beside it
        assert page.locator(f"#walk-flags [data-flag='{f['name']}']").count() == 1
    shot(page, "frame-walked")
    # a walk's refusal of --freq is shown in the walking section, not beside the robot's own frequencies
    page.locator("#walk-freq").fill("20,abcHz")
    page.locator("#walk-go").click()
    page.wait_for_function("document.body.dataset.walk === 'failed'", timeout=60e3)
    assert page.locator("#walking .field-error[data-fields~='--freq']").is_visible()
    assert page.locator("#walk-freq").evaluate("e => e.classList.contains('bad')")
    assert page.locator(".field-error[data-fields='--freq freq']").is_hidden()


def test_walk_page_runs_a_job_with_progress(page, server, capsys):
    page.goto(f"{server}/walk")
    page.locator("#robot").select_option("bristle_robot")
    page.locator("#cycles").fill("4")
    page.locator("#steps").fill("60")  # a short gait: the page, not the engine, is under test
    page.locator("#go").click()
    page.wait_for_function("['done', 'failed'].includes(document.body.dataset.state)", timeout=120e3)
    assert page.evaluate("document.body.dataset.state") == "done"
    a = page.evaluate("window.lastAnswer")
    cli = cli_json(capsys, ["walk", str(EXAMPLES / "bristle_robot.toml"), "--cycles", "4", "--steps", "60"])
    assert a == cli
    assert page.locator("#progress").evaluate("e => e.value") == 1
    for f in cli["flags"]:  # each flag on the page, beside a number
        assert page.locator(f"#answer [data-flag='{f['name']}']").count() >= 1
    # the gait animated: the frame drawn frame after frame, its feet and the ground
    assert page.locator("#gait").is_visible()
    first = page.evaluate("document.body.dataset.gaitFrame")
    page.wait_for_function(f"document.body.dataset.gaitFrame !== '{first}'", timeout=10e3)
    assert page.locator("#gait .scatterlayer .trace").count() == 3
    shot(page, "walk")


def test_frame_and_walk_pages_cancel_their_walks_through_the_one_job_code(page, server):
    """The frame page's walking section and the walk page run their walks through softbot.job, the one polling
    and cancel code of the explorer (the design pages' designJob is built on it): their scripts make no job
    request of their own; each page says "busy" while its walk runs, Cancel ends it on the server (the job says
    cancelled, nothing is drawn) and the page is ready for another; a refusal is shown beside its field."""
    for script in ("frame.js", "walk.js"):  # the pages keep their fields and display, not a job's life
        text = page.request.get(f"{server}/static/{script}").text()
        assert "/api/jobs/${" not in text and "DELETE" not in text, script
    page.goto(f"{server}/frame")
    assert settled(page) == "ready"
    _start_long_walk(page, "walk-", go="walk-go", text="walk-text", state="walk")
    assert page.locator("#walk-go").is_disabled() and page.locator("#walk-stop").is_enabled()
    _cancel_walk(page, server, stop="walk-stop", text="walk-text", state="walk", job="lastWalkJob")
    assert page.locator("#walk-go").is_enabled() and page.locator("#walk-stop").is_disabled()
    assert page.evaluate("document.getElementById('speed').data.every(t => !t.name.startsWith('walked'))")
    assert page.evaluate("document.body.dataset.state") == "ready"  # the robot's own answer stays shown
    shot(page, "frame-walk-cancelled")

    page.goto(f"{server}/walk")
    page.locator("#robot").select_option("bristle_robot")
    page.locator("#cycles").fill("x")  # refused by the walk job: the command's line beside --cycles
    page.locator("#go").click()
    assert settled(page, state=("done", "failed", "error")) == "failed"
    assert page.locator(".field-error[data-fields~='--cycles']").is_visible()
    assert page.locator("input.bad").evaluate_all("els => els.map(e => e.id)") == ["cycles"]
    _start_long_walk(page, "", go="go", text="progress-text", state="state")
    assert page.locator(".field-error:visible").count() == 0 and page.locator("input.bad").count() == 0
    assert page.locator("#go").is_disabled() and page.locator("#map").is_disabled()
    _cancel_walk(page, server, stop="stop", text="progress-text", state="state", job="lastJob")
    assert page.locator("#go").is_enabled() and page.locator("#map").is_enabled()
    assert page.locator("#stop").is_disabled()
    assert page.locator("#answer tbody tr").count() == 0
    shot(page, "walk-cancelled")


# 551 frequencies, 69 chunks of 8: tens of seconds even with the walk compiled (cancelled after a chunk)
LONG_WALK = {"freq": "5:60:0.1Hz", "cycles": "8", "steps": "200"}


def _start_long_walk(pg, prefix: str, go: str, text: str, state: str) -> None:
    """LONG_WALK in the page's fields (ids ``prefix`` + name), started by ``#go``: running, "busy"."""
    for name, value in LONG_WALK.items():
        pg.locator(f"#{prefix}{name}").fill(value)
    pg.locator(f"#{go}").click()
    pg.wait_for_function(f"document.getElementById('{text}').textContent.startsWith('frequencies')", timeout=120e3)
    assert pg.evaluate(f"document.body.dataset.{state}") == "busy"


def _cancel_walk(pg, server: str, stop: str, text: str, state: str, job: str) -> None:
    """``#stop`` clicked: the page and the server (the job ``window[job]``) both say cancelled, no result."""
    pg.locator(f"#{stop}").click()
    pg.wait_for_function(f"['done', 'failed', 'cancelled'].includes(document.body.dataset.{state})", timeout=60e3)
    assert pg.evaluate(f"document.body.dataset.{state}") == "cancelled"
    assert pg.locator(f"#{text}").inner_text().startswith("cancelled")
    got = pg.request.get(f"{server}/api/jobs/{pg.evaluate(f'window.{job}')}").json()
    assert got["state"] == "cancelled" and "result" not in got


def test_design_page_bad_field_shows_the_cli_line_beside_it(page, server, capsys):
    """The design page's refusal (found before any search: cheap) is the command's line, beside its field;
    its answers are the command's --json (test_serve)."""
    page.goto(f"{server}/design")
    assert page.locator("nav a.here").inner_text() == "designs"
    page.locator("#blocks").fill("9")
    page.locator("#go").click()
    page.wait_for_function("['done', 'failed', 'error'].includes(document.body.dataset.state)", timeout=60e3)
    assert page.evaluate("document.body.dataset.state") == "failed"
    capsys.readouterr()
    assert main(["design", "chain", "--target", "12,0,38mm @ 2kV", "--blocks", "9", "--from", "29-42"]) == 2
    line = capsys.readouterr().err.strip()
    slot = page.locator(".field-error[data-fields~='--blocks']")
    assert slot.is_visible() and slot.inner_text() == line
    shot(page, "design-bad-field")


def test_design_page_cancels_its_search(page, server):
    """Cancel on the design page ends the search on the server (its worker process, test_serve): the job and
    the page say cancelled, and the page is ready for another design (4 blocks of all 84: minutes of search)."""
    page.goto(f"{server}/design")
    page.locator("#target").fill("12,0,38mm")
    page.locator("#blocks").fill("4")
    page.locator("#from").fill("")
    page.locator("#go").click()
    page.wait_for_function("document.getElementById('progress-text').textContent.includes('searching')",
                           timeout=120e3)
    assert page.locator("#go").is_disabled() and page.locator("#stop").is_enabled()
    page.locator("#stop").click()
    assert settled(page, timeout=30, state=("done", "failed", "cancelled")) == "cancelled"
    assert page.locator("#progress-text").inner_text().startswith("cancelled")
    assert page.locator("#go").is_enabled() and page.locator("#stop").is_disabled()
    job = page.request.get(f"{server}/api/jobs/{page.evaluate('window.lastJob')}").json()
    assert job["state"] == "cancelled" and "result" not in job
    assert page.locator("#designs tbody tr").count() == 0
    shot(page, "design-cancelled")


def test_design_gripper_page_runs_a_design_and_shows_the_api_numbers(page, server, capsys):
    """The gripper design page: a bad field is refused with the command's line beside it (before any search);
    then the smallest design (one finger, one forward solve) runs as a job with its progress, and the table
    shows the job's answer as the API gives it (itself the CLI's --json: test_serve)."""
    page.goto(f"{server}/design-gripper")
    # the one nav bar softbot.js puts on every page: every page linked, this one marked
    hrefs = page.locator("nav a").evaluate_all("els => els.map(e => e.getAttribute('href'))")
    assert hrefs == ["/chain", "/frame", "/walk", "/grasp", "/sweep", "/design", "/design-gripper"]
    assert page.locator("nav a.here").get_attribute("href") == "/design-gripper"
    assert page.title() == "softbot explorer: gripper designs"  # the one shell's head, named by softbot.nav
    # the gripper's and object's fields are the grasp page's (softbot.graspFields), at the design's defaults
    assert page.locator("fieldset input").evaluate_all("els => els.map(e => e.id)") == [
        *GRASP_IDS, "safety", "blocks", "from", "top", "verify"]
    assert page.locator("#voltage").input_value() == "0:2.8:0.05kV"  # softbot design gripper's ramp
    small = {"from": "36", "voltage": "0:2.8:0.2kV", "top": "1", "verify": "1"}
    for name, value in {**small, "safety": "0.9"}.items():
        page.locator(f"#{name}").fill(value)
    page.locator("#go").click()
    assert settled(page, state=("done", "failed", "error")) == "failed"
    capsys.readouterr()
    assert main(["design", "gripper", "--safety", "0.9"]) == 2
    line = capsys.readouterr().err.strip()
    slot = page.locator(".field-error[data-fields~='--safety']")
    assert slot.is_visible() and slot.inner_text() == line
    assert page.locator("input.bad").input_value() == "0.9"
    page.locator("#safety").fill("1.1")
    page.locator("#go").click()
    assert settled(page, state=("done", "failed", "error")) == "done"
    assert page.locator(".field-error:visible").count() == 0
    job = page.request.get(f"{server}/api/jobs/{page.evaluate('window.lastJob')}").json()
    assert job["state"] == "done" and job["progress"] == 1
    (d,) = job["result"]["answer"]["designs"]
    row = page.locator("#designs tbody tr")
    assert row.count() == 1 and row.locator("td.ids").inner_text() == "36,36"
    assert row.locator("td.force").inner_text() == shown(d["grasp_force_N"])
    assert row.locator("td.margin").inner_text() == shown(100 * d["margin"])
    for f in d["flags"]:  # each of the design's flags beside its force
        assert row.locator(f"td.flags [data-flag='{f['name']}']").count() == 1
    print(f"gripper design shown: {d['ids']} x{d['fingers']} at {d['voltage_kV']} kV, "
          f"{d['grasp_force_N']:.4g} N against {d['required_force_N']:.4g} N required")
    shot(page, "design-gripper")


# the fields the grasp page and the gripper design page share, in order (softbot.js's graspFields)
GRASP_IDS = ["fingers", "object_mass", "object_width", "friction", "base_angle", "base_gap", "voltage"]


def test_grasp_page(page, server, capsys):
    page.goto(f"{server}/grasp")
    assert page.title() == "softbot explorer: grippers"
    assert page.locator("fieldset input").evaluate_all("els => els.map(e => e.id)") == ["ids", *GRASP_IDS]
    # each field with its error slot after it, naming the CLI's option first among the field's names
    slots = page.locator("fieldset label + span.field-error").evaluate_all(
        "els => els.map(e => e.dataset.fields.split(' ')[0])")
    assert slots == ["--ids", "--fingers", "--object-mass", "--object-width", "--friction", "--base-angle",
                     "--base-gap", "--voltage"]
    page.locator("#voltage").fill("0:2.8:0.4kV")
    page.wait_for_function("window.lastFields && window.lastFields.voltage === '0:2.8:0.4kV' && "
                           "document.body.dataset.state === 'ready'", timeout=120e3)
    a = page.evaluate("window.lastAnswer")
    cli = cli_json(capsys, ["grasp", "--voltage", "0:2.8:0.4kV"])
    assert a == cli
    assert page.locator("#required").inner_text() == shown(cli["required_force_N"])
    shot(page, "grasp")


def test_sweep_page_plots_an_output_against_an_axis(page, server):
    import xarray as xr

    nc = Path(__file__).with_name("sweep_finger_chain.nc")
    page.goto(f"{server}/sweep")
    page.locator("#file").set_input_files(str(nc))
    settled(page, timeout=60)
    page.locator("#output").select_option("total_theta_deg")
    page.locator("#axis").select_option("voltage")
    page.locator("#slices select[data-dim='tip.load']").select_option("1")  # held at 3 g
    plot = page.evaluate("window.lastPlot")
    with xr.open_dataset(nc, engine="scipy") as ds:
        want = ds["total_theta_deg"].isel({"tip.load": 1}).values.tolist()
        assert plot["x"] == ds["voltage"].values.tolist()
    assert plot["y"] == want
    shot(page, "sweep")
