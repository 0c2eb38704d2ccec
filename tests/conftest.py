import os
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

import softbot  # noqa: E402

softbot.configure()  # float64 and the compilation cache, as the softbot command sets them

# The modules whose tests compare computed numbers with references at tight tolerances (closed forms,
# regression pins, one path against another). `make test` runs them a second time under another
# arithmetic (OPENBLAS_CORETYPE=Prescott, XLA_FLAGS="--xla_cpu_max_isa=AVX --xla_cpu_use_fusion_emitters=true":
# another BLAS kernel, XLA instruction set and XLA's code emitters, XLA's default ones where configure()
# does not choose the loop emitters: softbot.configuration.loop_emitters), as `pytest -m numeric`, so a
# test that pins digits one machine's kernels happen to give fails here before it fails on a user's
# machine (issue 17). The set is the cheap half of the suite's reference tests: the XLA flag changes the
# compile cache's key, so this run compiles anew.
# Left out and why: the chain bounds (inequalities with margins, no digits), the design and CLI tests
# (built on these modules' numbers), the walking reproductions (each runs its own other-arithmetic
# subprocess test), the process tests (both sides run under the same arithmetic).
NUMERIC = {
    "test_laws", "test_pullin", "test_block", "test_identify", "test_table", "test_grasp", "test_fit",
    "test_frame_beams", "test_frame_continuum", "test_frame_harmonic", "test_frame_prestress", "test_frame_spec",
    "test_frame_sweeps", "test_piezo_patch", "test_stickslip", "test_walking", "test_material_laws",
}


def pytest_configure(config: pytest.Config) -> None:
    import worker_crashes  # tests/ is on sys.path: this conftest's folder

    config.pluginmanager.register(worker_crashes, "softbot_worker_crashes")
    config.addinivalue_line("markers", "numeric: compares numbers with references; run again under another "
                            "arithmetic by `make test`")


# The modules that share one expensive computation (the session fixtures below) run in one xdist worker
# (`--dist loadgroup`); every other module is its own group, as under `--dist loadfile`, so what a module
# compiles is compiled once. The bristle robot's reproduction alone is about 3 minutes of CPU (issue 17).
SHARED_GROUPS = {
    "test_bristle_robot": "bristle-robot", "test_frame_cli": "bristle-robot", "test_frame_sweeps": "bristle-robot",
    "test_bristle_walk": "bristle-robot", "test_bristle_walk_validity": "bristle-robot",
}


# SOFTBOT_TEST_COMPILES=FILE: one line per test appended to FILE (tab-separated: node id, wall s, XLA
# compiles, their seconds, persistent-cache hits), to see where a cold run's compile time goes.
_COMPILES = os.environ.get("SOFTBOT_TEST_COMPILES")
_counts = {"n": 0, "s": 0.0, "hits": 0}


def _count_compile(event: str, duration: float, **_: Any) -> None:
    if event == "/jax/core/compile/backend_compile_duration":
        _counts["n"] += 1
        _counts["s"] += duration


def _count_hit(event: str, **_: Any) -> None:
    if event == "/jax/compilation_cache/cache_hits":
        _counts["hits"] += 1


if _COMPILES:
    import jax.monitoring

    jax.monitoring.register_event_duration_secs_listener(_count_compile)
    jax.monitoring.register_event_listener(_count_hit)

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item: pytest.Item, nextitem: Any) -> Any:
        import time

        before, t0 = dict(_counts), time.perf_counter()
        yield
        dt = time.perf_counter() - t0
        with open(_COMPILES, "a") as f:
            f.write(f"{item.nodeid}\t{dt:.2f}\t{_counts['n'] - before['n']}\t{_counts['s'] - before['s']:.2f}"
                    f"\t{_counts['hits'] - before['hits']}\n")


@pytest.hookimpl(tryfirst=True)  # before xdist reads the groups into the node ids
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        module = getattr(item, "module", None)
        if module is None:
            continue
        name = module.__name__.rsplit(".", 1)[-1]
        if name in NUMERIC:
            item.add_marker(pytest.mark.numeric)
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(SHARED_GROUPS.get(name, name)))


@pytest.fixture(scope="session")
def study_memo() -> Any:
    """One Memo (softbot.studies.engines.memo) for the session: the reproductions and the studies they are built
    on computed once, whichever test asks first."""
    from softbot.studies.engines.memo import Memo

    return Memo()


@pytest.fixture(scope="session")
def bristle_rows(study_memo: Any) -> dict[str, Any]:
    """``softbot reproduce bristle-robot``'s rows by quantity, computed once per test session."""
    from softbot.studies.papers.reproduce import bristle_robot

    return {r.quantity: r for r in bristle_robot.run(study_memo)}


@pytest.fixture(scope="session")
def bristle_computed(study_memo: Any) -> Callable[..., Any]:
    """The bristle robot's modal study (``reproduce.bristle_robot.computed``) per payload, once per session."""
    from softbot.studies.papers.reproduce import bristle_robot

    def get(payload: str = "0 g") -> Any:
        return bristle_robot.computed(payload, study_memo)

    return get


@pytest.fixture(scope="session")
def bristle_walk_computed(study_memo: Any) -> Any:
    """Every walking number of the bristle robot's docs and reproduction (``bristle_walk.computed``), once."""
    from softbot.studies.papers import bristle_walk

    return bristle_walk.computed(study_memo)


@pytest.fixture(scope="session")
def crawler_rows(study_memo: Any) -> dict[str, Any]:
    """``softbot reproduce piezo-crawler``'s rows by quantity, computed once per test session."""
    from softbot.studies.papers.reproduce import piezo_crawler

    return {r.quantity: r for r in piezo_crawler.run(study_memo)}
