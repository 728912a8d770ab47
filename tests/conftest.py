"""Shared fixtures: small worlds built from plain data; the suite's Hypothesis settings and its
quick tier (QUICK: what `pytest -m quick` runs)."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

from lan2cb.world import World, world_from_data

# No unit test asserts a wall-clock bound, Hypothesis' own included: its per-example deadline
# (200 ms by default) and its too-slow health check fail on a busy machine, not on a bug.
settings.register_profile("lan2cb", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("lan2cb")

# -- the quick tier (pytest -m quick) -------------------------------------------------------------

QUICK: dict[str, list[str]] = {
    "world": ["test_world.py", "test_world_text.py"],
    "sim": ["test_sim.py", "test_coverage.py"],
    "behaviors": [
        "test_alloc.py",
        "test_controller.py",
        "test_goals.py",
        "test_herding.py",
        "test_herding_model.py",
        "test_knowledge.py",
        "test_motion.py",
        "test_packs_kb.py",
        "test_patterns_pack.py",
        "test_targets.py",
        "test_shield.py::test_intervention_reasons",
        "test_shield.py::test_head_on_robots_report_each_other_and_never_touch",
        "test_shield.py::test_robot_pushed_inside_a_forbidden_polygon_gets_out",
        "test_shield_fast.py::test_quiet_scan_is_conservative",
        "test_commands_vector.py::test_the_array_path_gives_the_velocities_of_per_robot_go_to",
        "test_commands_vector.py::test_compact_and_per_robot_states_show_the_same_views",
        "test_commands_vector.py::test_team_commands_are_shown_to_large_teams_only",
    ],
    "bt": [
        "test_bt_semantics.py",
        "test_id_ranges.py",
        "test_bt.py::test_round_trip_json_file_and_schema",
        "test_bt.py::test_hold_and_trace_path_actions",
        "test_replan_reconcile.py",
        "test_bt.py::test_many_bad_ids_or_points_of_one_action_are_one_problem_each_kind",
    ],
    "llm": [
        "test_openai_provider.py",
        "test_llm.py::test_price_overrides",
        "test_llm.py::test_token_counts_are_exact_for_openai_models",
        "test_llm_timeout.py::test_waits_are_planned_on_the_time_left",
        "test_llm_timeout.py::test_retries_and_waits_never_exceed_the_total",
        "test_llm_timeout.py::test_retry_after_beyond_the_deadline_fails_at_once",
        "test_llm_timeout.py::test_call_runner_returns_raises_and_abandons",
        "test_llm_timeout.py::test_default_limit_and_its_validation",
        "test_manual.py::test_provider_answers_from_reply_files",
        "test_manual.py::test_timeout_raises_an_llm_error",
        "test_manual.py::test_empty_and_growing_reply_waits_until_stable",
        "test_cache.py::test_requests_from_session",
    ],
    "prompts, planner": [
        "test_replies.py",
        "test_code_modes.py::test_the_whole_tree_is_coded_in_one_call",
        "test_code_modes.py::test_the_scripted_provider_serves_code_unit_by_unit",
        "test_completion.py::test_allowed_python_in_the_prompt_comes_from_the_gate",
        "test_completion.py::test_units_of_one_node_share_memory_and_other_nodes_do_not",
        "test_mutations.py::test_the_mutations_are_deterministic",
        # one whole mission end to end: planner, code generation, sandbox, simulator, oracle
        "test_pipeline.py::test_mission_succeeds_offline[A01_visit_gather_enclose-template]",
    ],
    "sandbox": [
        "test_gate.py",
        "test_sandbox_attacks.py",
        "test_sandbox.py::test_state_and_lib_surface",
        "test_sandbox.py::test_execute_results_are_validated",
        "test_sandbox.py::test_memory_persists_and_is_isolated_per_unit",
        "test_sandbox.py::test_conditions_must_be_exactly_bool",
        "test_sandbox.py::test_soft_budget_interrupts_endless_loops",
        "test_sandbox.py::test_faults_are_recorded_with_line_and_tick",
        "test_sandbox_channel.py::test_decode_raises_only_decode_errors",
        "test_sandbox_channel.py::test_tick_reply_shapes",
        "test_sandbox_channel.py::test_tick_and_load_reply_shapes_accepted",
        "test_sandbox_channel.py::test_a_plain_dict_path_beyond_the_cap_is_refused_before_validation",
        "test_sandbox_hardening.py::test_threads_and_processes_cannot_start",
    ],
    "runtime": [
        "test_signals.py::test_handlers_record_signals_and_are_restored",
        "test_signals.py::test_an_interruptible_section_ends_at_once",
        "test_signals.py::test_handler_raises_only_inside_a_section_and_forces_at_the_third_signal",
        "test_runfolder.py::test_validate_a_run_folder_checks_its_final_plan",
        "test_runfolder.py::test_force_never_deletes_what_a_run_did_not_write",
        "test_runfolder.py::test_validate_reports_bad_units_and_trees",
        "test_runfolder.py::test_run_without_plan_or_llm_is_bad_input",
        "test_runfolder.py::test_replay_of_a_non_run_folder",
        "test_executive.py::test_a_faulting_unit_is_disabled_its_node_fails_and_its_robots_hold",
    ],
    "bench": [
        "test_oracles.py::test_oracle_rejects_an_idle_run",
        "test_cli.py::test_bench_only_takes_several_ids",
        "test_cli.py::test_an_interrupted_bench_run_is_not_done",
        "test_sandbox_hardening.py::test_bench_takes_max_wall",
    ],
    "viz": [
        "test_viz.py::test_legend_lists_every_status_colour",
        "test_viz.py::test_gif_shows_the_panel_legend_and_stopped",
        "test_report.py::test_partial_run_folder_and_not_a_run_folder",
        "test_report.py::test_timeline_segments_across_a_replan",
        "test_report.py::test_report_shows_stopped_nodes",
        "test_report.py::test_ids_text",
        "test_report.py::test_markdown_blocks",
    ],
    "cli, top-level modules (mission, validate, demo, files, idranges, jsontext)": [
        "test_validate.py",
        "test_examples.py::test_examples_validate",
        "test_cli.py::test_schema",
        "test_cli.py::test_validate_ok",
        "test_cli.py::test_validate_scene_problems",
        "test_cli.py::test_validate_missing_file",
        "test_cli.py::test_validate_broken_world_prints_each_problem",
        "test_cli.py::test_run_refuses_a_bad_time_limit_or_condition_period",
        "test_cli.py::test_demo_bad_pen",
    ],
    "ros2": [
        "test_fleet.py",
        "test_ros2_messages.py",
        "test_bridge.py::test_bad_fleet_file_one_line_errors",
        "test_bridge.py::test_measured_poses_outside_the_arena_are_refused",
        "test_bridge.py::test_body_twist_gives_the_simulators_motion",
        "test_fleet_serve.py::test_step_conventions_exactly",
        "test_fleet_serve.py::test_mocap_robot_odometry_object_and_transform",
        "test_fleet_serve.py::test_cli_bad_input",
        "test_export_mcap.py::test_the_cli_reports_what_it_wrote",
        "test_export_mcap.py::test_message_definitions_hold_every_dependency",
        "test_export_mcap.py::test_not_a_run_folder_is_one_line",
    ],
}
"""The quick tier for the edit loop, by the package each entry covers: whole modules
(``test_x.py``), tests (``test_x.py::name``, all its parameters) or one parameter set
(``test_x.py::name[id]``). ``pytest -m quick`` runs them: every package of ``src/lan2cb`` in under
2 minutes on the 2-core machine. A test in no entry runs only in the whole suite."""
QUICK_ENTRIES = frozenset(entry for entries in QUICK.values() for entry in entries)


def _missing_quick_entries() -> list[str]:
    """Entries that name no test module or no test function (a renamed or removed test)."""
    here = Path(__file__).resolve().parent
    missing = []
    for entry in sorted(QUICK_ENTRIES):
        module, _, test = entry.partition("::")
        path = here / module
        name = test.split("[", 1)[0]
        if not path.is_file() or (
            name and not re.search(rf"^def {name}\(", path.read_text(encoding="utf-8"), re.M)
        ):
            missing.append(entry)
    return missing


def pytest_configure(config: pytest.Config) -> None:
    """A stale QUICK entry stops ``-m quick`` (the tier would silently shrink) and is a warning
    in any other run."""
    missing = _missing_quick_entries()
    if missing:
        message = f"tests/conftest.py QUICK names no such test: {', '.join(missing)}"
        if "quick" in (config.getoption("markexpr", "") or ""):
            raise pytest.UsageError(message)
        config.issue_config_time_warning(pytest.PytestConfigWarning(message), stacklevel=2)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        module = item.path.name
        name = getattr(item, "originalname", item.name)
        keys = (module, f"{module}::{name}", f"{module}::{item.name}")
        if any(key in QUICK_ENTRIES for key in keys):
            item.add_marker(pytest.mark.quick)


BASE_WORLD: dict[str, Any] = {
    "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 8},
    "robots": [
        {"id": 0, "position": [1, 1]},
        {"id": 1, "position": [2, 1]},
        {"id": 2, "position": [3, 1]},
    ],
    "objects": [{"id": 0, "kind": "herdable", "position": [5, 5]}],
    "regions": [
        {"id": 0, "name": "pen", "circle": {"center": [8, 6], "radius": 1}},
        {"id": 1, "name": "lake", "forbidden": True, "polygon": [[4, 2], [6, 2], [6, 3], [4, 3]]},
    ],
    "obstacles": [{"id": 0, "circle": {"center": [7, 2], "radius": 0.5}}],
}


SANDBOX_STATE: dict[str, Any] = {
    "time": 1.0,
    "robots": [
        {"id": i, "position": [1.0 + i, 1.0], "velocity": [0, 0], "heading": 0} for i in range(3)
    ],
    "objects": [{"id": 0, "position": [5.0, 5.0], "velocity": [0, 0]}],
    "coverage": {0: 0.5},
}
"""A dynamic state for BASE_WORLD, as the executive sends it to the sandbox."""
HEALTHY_UNIT = "def execute(state, lib, memory):\n    return {0: lib.commands.go_to(state.region(0).centroid)}\n"
"""An execute unit that always works (the control in attack tests)."""


@pytest.fixture
def world_data() -> dict[str, Any]:
    """A fresh, valid world as plain data (mutate it freely)."""
    return copy.deepcopy(BASE_WORLD)


@pytest.fixture
def world(world_data: dict[str, Any]) -> World:
    """A small valid world: 3 robots, a pen, a forbidden lake, one obstacle."""
    return world_from_data(world_data)


DATASET = __import__("pathlib").Path(__file__).resolve().parent.parent / "data" / "missions"


@pytest.fixture(scope="session")
def reference_run(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """``reference_run(mission_id)``: the run folder of the mission on its reference responses
    (default options), made once per test session."""
    from lan2cb.llm import ScriptedProvider
    from lan2cb.mission import load_mission
    from lan2cb.planner.pipeline import run_mission

    cache: dict[str, object] = {}
    root = tmp_path_factory.mktemp("reference-runs")

    def get(mission: str):  # type: ignore[no-untyped-def]
        if mission not in cache:
            folder = DATASET / mission
            out = root / mission
            oracle = folder / "oracle.py"
            run_mission(load_mission(folder), ScriptedProvider(folder / "reference.yaml"), out,
                        oracle=oracle if oracle.is_file() else None, gif=False)  # fmt: skip
            cache[mission] = out
        return cache[mission]

    return get


def alive(pid: int) -> bool:
    """True while process ``pid`` runs (not gone, not a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")
