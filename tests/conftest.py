"""Shared test settings: a seeded generator and a bounded hypothesis profile."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# deterministic (derandomize) and leaving no example database in the working tree
settings.register_profile("dipc", max_examples=200, deadline=None, derandomize=True,
                          database=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dipc-long", max_examples=5000, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("DIPC_HYPOTHESIS_PROFILE", "dipc"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


@pytest.fixture(autouse=True, scope="module")
def _registry_of_the_file():
    """What a test file registers (test_architecture's toy plants and controllers) ends with the
    file: the next file in the same process sees the shipped registry, and its name lists."""
    from dipc.core import registry

    tables = (registry._PLANTS, registry._PLANT_FACTORIES, registry._CONTROLLERS,
              registry._SETTINGS, registry._CONTROLLER_PLANTS)
    saved = [dict(t) for t in tables]
    yield
    for t, old in zip(tables, saved, strict=True):
        t.clear()
        t.update(old)


@pytest.fixture(scope="module")
def own_trajopt_cache(tmp_path_factory):
    """A trajopt plan cache of the test module's own (``pytestmark = pytest.mark.usefixtures(
    "own_trajopt_cache")``): its plans are solved once and shared by its tests, and never read
    from or written to the user's cache."""
    mp = pytest.MonkeyPatch()
    mp.setenv("DIPC_TRAJOPT_CACHE", str(tmp_path_factory.mktemp("trajopt_cache")))
    yield
    mp.undo()


# ---- the quick subset: `pytest -m "not compile"` ------------------------------------------------

#: The compile-heavy tests, marked ``compile``: they run a compiled closed loop, batch or
#: environment (numba compiles it on a cold cache: 30–60 s each; loads it on a warm one) or a
#: command that does. A module name marks all its tests; ``module::test`` one test with all its
#: parameters. ``pytest -m "not compile"`` runs the rest: the quick edit–test loop. A test not
#: on the list that runs a loop in its own process fails, naming the list (below).
COMPILE = (
    "test_animate::test_a_pendubot_run_animates_from_the_command_line",
    "test_animate::test_a_stopped_run_shows_the_last_finite_state",
    "test_animate::test_blitted_frames_equal_full_redraws",
    "test_animate::test_chain_frames_draw_every_link_where_the_state_puts_it",
    "test_animate::test_default_dpi_by_format",
    "test_animate::test_every_impulse_is_drawn",
    "test_animate::test_frame_indices_follow_fps_and_speed",
    "test_animate::test_geometry_matches_the_state",
    "test_animate::test_gif_written_with_every_frame",
    "test_animate::test_html_plays_offline",
    "test_animate::test_input_arrows_point_with_the_inputs",
    "test_animate::test_mp4_with_ffmpeg",
    "test_animate::test_pixels_follow_the_cart",
    "test_animate::test_progress_lines_when_not_on_a_terminal",
    "test_animate::test_rail_limits_drawn_only_when_finite",
    "test_animate::test_render_frame_differs_between_states",
    "test_animate::test_saved_frames_draw_the_peaks",
    "test_animate::test_torque_arc_head_points_along_the_turn",
    "test_approach_brake::test_the_paper_waits_for_rest_and_the_profile_brakes_instead",
    "test_architecture::test_generated_plants_balance_under_the_generic_lqr_on_the_batch_path",
    "test_architecture::test_realtime_face_of_any_compiled_controller",
    "test_architecture::test_simulate_runs_any_compiled_controller_and_notes_the_python_engine",
    "test_architecture::test_switch_catches_at_the_first_sample_inside_the_catch_region",
    "test_architecture::test_switch_started_inside_is_the_catch_controller_alone",
    "test_architecture::test_toy_controller_gets_a_study_axis_from_its_settings",
    "test_architecture::test_toy_controller_runs_on_the_compiled_batch_path",
    "test_architecture::test_toy_plant_gets_study_axes_from_its_states_and_parameters",
    "test_architecture::test_toy_plant_gets_the_loop_and_the_generic_lqr",
    "test_batch_inputs::test_a_run_stops_at_its_joint_limits_whatever_run_0_sets",
    "test_batch_inputs::test_the_first_runs_of_a_batch_draw_what_a_smaller_batch_draws",
    "test_batch_inputs::test_the_model_errors_are_drawn_in_run_order_from_seed_1",
    "test_batch_inputs::test_the_paper_face_and_the_generic_batch_give_the_same_runs",
    "test_benchmark::test_a_violated_link1_limit_ends_the_run_as_a_failure",
    "test_benchmark::test_any_registered_controller_runs_on_the_generic_path",
    "test_benchmark::test_box_is_applied_before_the_other_options",
    "test_benchmark::test_quick_benchmark_writes_the_leaderboard_and_resumes",
    "test_benchmark::test_robustness_share_equals_single_runs_of_the_changed_plant",
    "test_by_name::test_a_batch_with_settings_per_run_gives_what_single_runs_give",
    "test_by_name::test_a_record_of_another_plant_is_drawn_as_series_and_refused_where_only_the_dipc_fits",
    "test_by_name::test_a_recorded_run_of_any_plant_follows_its_equations",
    "test_by_name::test_a_study_of_the_pendubot_gives_what_single_runs_give",
    "test_by_name::test_cli_params_file_sets_the_model",
    "test_by_name::test_cli_refuses_a_bad_choice_in_one_line",
    "test_by_name::test_cli_simulates_any_plant_by_name",
    "test_by_name::test_the_lqr_run_converges_as_its_discrete_closed_loop_says",
    "test_cli::test_a_plant_that_differs_from_the_model",
    "test_cli::test_animate",
    "test_cli::test_animate_bad_input",
    "test_cli::test_animate_mp4_without_ffmpeg",
    "test_cli::test_degrees_and_odd_parameters_warn_in_one_line",
    "test_cli::test_overwrite_protection_checks_every_target_first",
    "test_cli::test_plot",
    "test_cli::test_plot_bad_input",
    "test_cli::test_plot_default_output_next_to_the_trajectory",
    "test_cli::test_real_process_exit_codes",
    "test_cli::test_reproduce",
    "test_cli::test_simulate_figure",
    "test_cli::test_simulate_prints_a_summary",
    "test_cli::test_simulate_writes_every_output",
    "test_compile_marks::test_a_run_is_seen_where_it_asks_for_its_loop",
    "test_control::test_approach_law_has_no_singularity_at_horizontal_link1",
    "test_control::test_case1_inputs_satisfy_21_and_23",
    "test_control::test_closed_forms_agree_with_direct_solve_where_a12_inverse_is_not_small",
    "test_control::test_sampled_brake_decay_matches_the_safe_rate_rule",
    "test_criteria::test_energy_equals_the_work_done_on_the_plant",
    "test_criteria::test_step_time_is_measured_and_positive",
    "test_dfki::test_a_perturbation_in_the_loop_is_the_pendubot_driven_by_the_torque",
    "test_dfki::test_a_profiles_kicks_in_the_loop_are_jumps_of_the_state",
    "test_dfki::test_pendubot_swings_up_under_dfki_rules_from_the_cli",
    "test_dfki::test_perturbation_profiles_follow_dfkis_draw",
    "test_dfki::test_robustness_runs_all_six_sweeps",
    "test_dfki::test_torque_noise_and_response_sweeps_carry_their_rig_into_each_run",
    "test_disturbance",
    "test_docs::test_document_runs_as_written",
    "test_docs::test_example_docstrings_are_documents_too",
    "test_docs::test_no_tracked_file_refers_to_a_path_outside_the_project",
    "test_docs::test_readme_reproduction_table_is_what_the_paper_run_gives",
    "test_drive_kick::test_a_narrow_band_catches_with_the_full_lqr_bit_for_bit",
    "test_drive_kick::test_the_benchmarks_kick_set_meets_the_issues_target",
    "test_drive_kick::test_without_the_kick_a_stuck_link_2_is_never_pumped_and_with_it_it_is",
    "test_energy::test_energy_spent_is_the_work_of_the_inputs",
    "test_energy::test_eq11_along_simulated_sampled_case1",
    "test_energy::test_passive_motion_conserves_energy_10s",
    "test_energy::test_rk4_energy_error_is_fourth_order",
    "test_energy::test_work_of_held_inputs_equals_energy_change",
    "test_energy_baseline::test_a_scenario_file_chooses_it_and_checks_its_settings",
    "test_energy_baseline::test_benchmark_runs_it_and_the_criteria_agree_with_the_loop",
    "test_energy_baseline::test_it_balances_in_the_ideal_box",
    "test_energy_baseline::test_python_and_compiled_engines_agree",
    "test_envs::test_bad_settings_and_actions_get_one_clear_error",
    "test_envs::test_every_plant_with_a_swingup_task_is_registered_with_a_vector_entry_point",
    "test_envs::test_gymnasium_env_checker_passes",
    "test_envs::test_leaving_the_rail_terminates_and_the_time_limit_truncates",
    "test_envs::test_reward_is_one_upright_at_rest_and_zero_hanging_and_bounded",
    "test_envs::test_same_step_autoreset_equals_gymnasiums_sync_vector_env_of_single_envs",
    "test_envs::test_the_papers_controller_swings_up_and_balances_seeded_episodes",
    "test_envs::test_the_parallel_step_equals_the_serial_one_and_single_envs_row_by_row",
    "test_envs::test_the_physics_agrees_with_a_second_integrator_and_converges_as_rk4",
    "test_envs::test_the_physics_equals_dipc_simulate_with_the_same_inputs",
    "test_envs::test_the_policy_in_the_env_is_the_controller_in_simulate",
    "test_envs::test_the_same_seed_gives_the_same_episode_and_another_seed_another",
    "test_envs::test_the_vector_env_equals_single_envs_with_the_same_seeds_across_autoresets",
    "test_envs::test_without_gymnasium_the_import_error_names_the_extra",
    "test_envs_sb3::test_the_adapter_keeps_sb3s_protocol",
    "test_envs_sb3::test_the_adapter_needs_same_step_and_refuses_mixed_options",
    "test_errata::test_errata1_printed_b1_breaks_energy_conservation",
    "test_examples::test_a_script_as_a_real_process",
    "test_examples::test_scenario_file_runs",
    "test_examples::test_script_runs",
    "test_export::test_mujoco_matches_dipc_simulate_passive",
    "test_fast_path::test_batch_memory_bound_100k_runs",
    "test_fast_path::test_batch_metrics_equal_single_run_summaries",
    "test_fast_path::test_batch_noise_is_seeded_and_thread_independent",
    "test_fast_path::test_batch_per_run_overrides",
    "test_fast_path::test_batch_runs_that_share_settings_land_on_their_own_rows",
    "test_fast_path::test_batch_trajectories_equal_single_runs",
    "test_fast_path::test_compiled_equals_python_engine",
    "test_fast_path::test_compiled_equals_python_engine_mismatched_plant",
    "test_fast_path::test_compiled_equals_python_engine_with_noise_delay_limits_substeps",
    "test_fast_path::test_fresh_compile_and_cache_load_agree_bit_for_bit",
    "test_fast_path::test_plain_python_equals_compiled",
    "test_fast_path::test_rk4_step_is_the_textbook_rk4",
    "test_fast_path::test_sincos_matches_libm",
    "test_fast_path::test_the_instruction_counts_workload_calls_the_loop_as_it_is",
    "test_fast_path::test_trig_and_shifted_trig",
    "test_friction::test_friction_dissipates_exactly_b0_xdot_squared",
    "test_friction::test_swing_up_with_cart_friction",
    "test_friction_budget::test_a_known_passive_friction_makes_the_first_coast_reach_the_top",
    "test_generalization::test_g1_coupling_of_the_last_pair",
    "test_generalization::test_g1_pair_on_a_held_base_is_the_pendubot",
    "test_generalization::test_g3_case1_acceleration_closed_form",
    "test_generalization::test_g4_stopping_loss",
    "test_generated_plants::test_committed_files_equal_the_generator",
    "test_generated_plants::test_compiled_kernels_equal_plain_python",
    "test_generated_plants::test_free_frictionless_motion_conserves_energy",
    "test_generated_plants::test_generated_dipc_equals_hand_tuned_kernels",
    "test_generated_plants::test_generated_dipc_equals_the_independent_sympy_model",
    "test_generated_plants::test_mass_and_bias_satisfy_lagranges_equations",
    "test_generated_plants::test_positions_are_the_joints_and_the_tip",
    "test_golden::test_reference_run_equals_0_1_0",
    "test_golden::test_roa_batch_equals_0_1_0",
    "test_golden::test_run_added_in_0_2_equals_0_2_0",
    "test_hardening_api::test_a_refused_action_changes_nothing_of_the_seeded_episode",
    "test_hardening_api::test_a_refused_vector_action_changes_nothing",
    "test_hardening_api::test_an_environment_at_the_limit_is_made",
    "test_hardening_api::test_one_encoder_glitch_is_one_fault_and_changes_nothing",
    "test_hardening_api::test_step_at_refuses_time_going_back_or_jumping",
    "test_hybrid::test_a_kick_trajopt_cannot_take_hands_over_and_the_run_balances",
    "test_hybrid::test_the_nominal_run_is_trajopts_and_never_recovers",
    "test_identify::test_a_log_round_trips_through_csv",
    "test_identify::test_a_log_that_moves_the_cart_but_hardly_the_links_names_the_links_parameters",
    "test_identify::test_an_idle_log_is_refused_naming_every_parameter",
    "test_identify::test_base_parameters_of_a_rig_that_differs_from_the_prior_within_1_percent",
    "test_identify::test_cli_excite_identify_simulate_round_trip",
    "test_identify::test_cli_refuses_a_poor_log_and_a_bad_prior_in_one_line",
    "test_identify::test_coulomb_and_viscous_cart_friction_are_recovered",
    "test_identify::test_excite_logs_encoder_counts",
    "test_identify::test_joint_friction_is_recovered_when_asked_for",
    "test_identify::test_regressor_times_base_parameters_is_the_models_generalized_force",
    "test_imports",
    "test_impulse::test_a_plant_registered_here_gets_its_step_face_with_no_controller_edit",
    "test_impulse::test_compiled_memory_starts_reset",
    "test_impulse::test_dipc_through_the_general_controller_is_the_papers",
    "test_impulse::test_the_triple_with_nothing_chosen_swings_up_from_hanging",
    "test_impulse::test_triple_swings_up_from_hanging_holding_the_cart_and_link1",
    "test_impulse_profiles::test_a_shaped_maneuver_of_the_pendubot_ends_at_rest_at_the_edge",
    "test_locked_catch::test_the_locked_catch_holds_where_the_full_lqr_runs_into_the_rail",
    "test_locked_catch::test_without_known_joint_2_friction_the_lock_changes_nothing",
    "test_loop_metrics::test_dipc_metrics_from_the_record_equal_those_tracked_per_sample",
    "test_loop_metrics::test_generated_plant_metrics_from_the_record_equal_those_tracked_per_sample",
    "test_model_properties",
    "test_model_symbolic::test_joint_force_and_F_match_newton_euler",
    "test_model_symbolic::test_link2_velocity_is_eq10",
    "test_model_symbolic::test_velocity_jump_and_stop_loss_match_impulse_momentum",
    "test_outputs::test_a_killed_writer_leaves_no_lock_behind",
    "test_outputs::test_a_manifest_cannot_make_a_study_delete_outside_its_folder",
    "test_outputs::test_a_studys_parts_folder_that_is_a_link_is_refused",
    "test_outputs::test_a_users_figure_of_a_report_figures_name_is_not_replaced",
    "test_outputs::test_damaged_manifest_is_reported_as_damaged",
    "test_outputs::test_damaged_results_parquet_is_one_line",
    "test_outputs::test_every_saving_function_refuses_an_existing_file",
    "test_outputs::test_plot_into_a_held_folder_is_refused_before_drawing",
    "test_outputs::test_second_simulate_into_a_held_folder_is_refused",
    "test_outputs::test_second_study_on_a_held_folder_is_refused",
    "test_outputs::test_study_deletes_only_what_it_wrote",
    "test_params::test_a_vanishing_size_is_refused_in_one_line",
    "test_params::test_bad_simulate_arguments",
    "test_params::test_degenerate_parameters_get_one_line_naming_the_field",
    "test_params::test_sampled_brake_behaviour_explains_the_rate_rule",
    "test_pendubot_leaderboard::test_fantoni_swings_up_under_the_dfki_rules",
    "test_pendubot_leaderboard::test_leaderboard_cells_equal_single_dfki_runs",
    "test_pendubot_leaderboard::test_robustness_cells_equal_dfki_robustness",
    "test_plot::test_a_notebook_shows_the_figure",
    "test_plot::test_a_stopped_run_with_nan_rows_still_plots",
    "test_plot::test_angles_are_plotted_wrapped_and_the_record_is_untouched",
    "test_plot::test_bad_extension_is_refused",
    "test_plot::test_custom_mode_names_get_colours",
    "test_plot::test_fig5_modes_shaded_and_labelled",
    "test_plot::test_fig5_panels_and_energy_line",
    "test_plot::test_input_panels_draw_the_limits",
    "test_plot::test_legends_never_cover_the_curves",
    "test_plot::test_mode_intervals_follow_the_modes",
    "test_plot::test_mode_strips_line_up_with_the_panel_columns",
    "test_plot::test_no_label_cut_off",
    "test_plot::test_other_figures",
    "test_plot::test_phase_and_energy_plots_explain_the_mode_colours",
    "test_plot::test_plots_take_params_and_an_axes",
    "test_plot::test_plotting_never_simulates",
    "test_plot::test_saving_by_extension",
    "test_pruned_supervisor::test_the_pruned_supervisor_runs_the_papers_swing_up_as_the_full_one",
    "test_python_engine::test_one_controller_through_both_engines_gives_one_trajectory",
    "test_python_engine::test_python_engine_stops_at_the_box_like_the_compiled_loop",
    "test_python_engine::test_the_python_engines_success_is_the_plants_settled_rule",
    "test_realtime::test_step_reproduces_the_closed_loop",
    "test_render::test_info_loops_names_the_loop_module_of_a_real_run",
    "test_report::test_stop_impulses_are_the_large_samples_of_the_paper_run",
    "test_rig::test_a_push_on_the_compiled_loop_is_the_python_engines",
    "test_rig::test_a_rig_that_changes_nothing_runs_the_ideal_loop",
    "test_rig::test_actuator_lag_is_a_first_order_response",
    "test_rig::test_an_overshooting_actuator_response_stays_within_the_input_limit",
    "test_rig::test_batches_draw_the_model_error_and_noise_from_their_seed",
    "test_rig::test_compute_delay_holds_the_first_commands_back",
    "test_rig::test_fine_encoders_change_nothing_and_coarse_ones_do",
    "test_rig::test_friction_dissipates_exactly_its_power",
    "test_rig::test_friction_free_step_is_the_plants_own_step",
    "test_rig::test_input_noise_alone_acts_on_the_plant",
    "test_rig::test_the_estimator_converges_on_a_noise_free_run",
    "test_rig::test_the_rig_stages_are_compiled_once_per_plant_for_every_controller",
    "test_scenario::test_one_control_period_is_the_shortest_run",
    "test_scenario::test_plant_table_changes_only_the_simulated_plant",
    "test_scenario::test_round_trip_property",
    "test_scenario::test_run_builds_the_controller_and_seeds_the_noise",
    "test_scenario::test_run_matches_calling_simulate_directly",
    "test_scenario::test_the_paper_scenario_is_the_generic_scenario_of_its_pair",
    "test_sim::test_a_run_within_the_limits_is_not_refused",
    "test_sim::test_a_start_angle_in_degrees_warns_naming_the_fix",
    "test_sim::test_durations_shorter_than_one_control_period_are_refused",
    "test_sim::test_engines_agree",
    "test_sim::test_joint1_limit_stops_the_run",
    "test_sim::test_limits_in_both_engines",
    "test_sim::test_measurement_noise_reproducible_and_seeded",
    "test_sim::test_mode_switch_events_have_time_mode_and_E2",
    "test_sim::test_ordinary_starts_do_not_warn",
    "test_sim::test_rail_limit_stops_the_run",
    "test_sim::test_recorded_step_is_the_plant_under_the_recorded_input",
    "test_sim::test_rk4_matches_solve_ivp_passive_and_lqr",
    "test_sim::test_rk4_matches_solve_ivp_swingup",
    "test_sim::test_run_length_and_time_grid",
    "test_sim::test_saturation_respected",
    "test_sim::test_simulate_many_refuses_a_state_of_strings_and_warns_on_degrees",
    "test_sim::test_simulate_many_takes_one_noise_std_for_all_six",
    "test_sim::test_the_dipc_controllers_are_faces_of_the_registrys_and_both_engines_agree",
    "test_studies_dask::test_cli_success_line_names_the_cluster",
    "test_studies_dask::test_connect_timeout_must_be_positive",
    "test_studies_dask::test_damaged_scheduler_file_is_one_line",
    "test_studies_dask::test_dask_cluster_equals_local_executor",
    "test_studies_dask::test_killed_dask_worker_has_its_chunk_redone",
    "test_studies_dask::test_scheduler_file",
    "test_studies_dask::test_scheduler_without_workers_says_so_and_gives_up",
    "test_studies_dask::test_unreachable_scheduler_is_a_config_error",
    "test_studies_roa::test_lqr_batch_equals_simulate_with_lqr_controller",
    "test_studies_roa::test_roa_bisection_is_seeded_and_resumable",
    "test_studies_roa::test_small_perturbations_converge_and_large_ones_do_not",
    "test_studies_run::test_a_row_equals_a_direct_simulate_many_call",
    "test_studies_run::test_a_worker_is_silent_about_what_the_plan_warned_of_once",
    "test_studies_run::test_caught_runs_that_have_not_settled_are_told_from_failures",
    "test_studies_run::test_changed_study_is_refused_unless_forced",
    "test_studies_run::test_cli_check_list_print_and_report",
    "test_studies_run::test_energy_metric_equals_the_recorded_runs",
    "test_studies_run::test_inline_study_rows_metadata_and_resume",
    "test_studies_run::test_interrupted_study_resumes_without_recomputing",
    "test_studies_run::test_killed_client_leaves_no_worker_behind",
    "test_studies_run::test_killed_worker_has_its_chunk_redone",
    "test_studies_run::test_local_processes_equal_inline_run_for_run",
    "test_studies_run::test_results_of_another_version_are_refused_unless_allowed",
    "test_studies_run::test_roa_figure_has_one_panel_per_variant",
    "test_studies_run::test_script_without_main_guard_is_told_what_to_add",
    "test_studies_spec::test_builtin_studies_parse_and_match_the_examples",
    "test_studies_spec::test_every_example_study_file_is_valid",
    "test_supervisor::test_a_push_the_lqr_cannot_absorb_is_followed_by_a_new_swing_up",
    "test_supervisor::test_a_small_push_is_absorbed_by_the_lqr",
    "test_supervisor::test_actuator_limits_are_respected_and_it_still_balances",
    "test_supervisor::test_catch_happens_inside_the_catch_region",
    "test_supervisor::test_e2_is_constant_while_link1_is_held",
    "test_supervisor::test_e2_rises_over_each_maneuver_as_errata_7_predicts",
    "test_supervisor::test_each_maneuver_starts_from_rest_the_way_case1_accelerates",
    "test_supervisor::test_every_start_class_ends_balanced",
    "test_supervisor::test_it_still_balances_when_the_plant_differs_from_the_model",
    "test_supervisor::test_link1_stays_inside_the_interval_while_pumping",
    "test_supervisor::test_net_gain_of_a_maneuver_matches_errata_7",
    "test_supervisor::test_no_coast_from_a_hold_whose_top_the_lqr_cannot_catch",
    "test_supervisor::test_paper_scenario_ends_balanced_with_the_cart_held",
    "test_supervisor::test_random_starts_end_balanced",
    "test_supervisor::test_reset_makes_runs_repeatable",
    "test_trajectory::test_csv_export",
    "test_trajectory::test_csv_refuses_to_overwrite",
    "test_trajectory::test_npz_refuses_to_overwrite",
    "test_trajectory::test_npz_round_trip_is_exact",
    "test_trajectory::test_npz_suffix_added",
    "test_trajectory::test_trajectory_accessors",
    "test_trajopt::test_a_cache_hit_does_not_solve_and_a_damaged_file_is_solved_again",
    "test_trajopt::test_a_run_started_elsewhere_than_the_plan_shows_in_its_metric",
    "test_trajopt::test_closed_loop_balances_in_the_ideal_box",
    "test_trajopt::test_minimum_time_plan_keeps_the_paper_box_and_its_run_balances",
    "test_trajopt::test_pendubot_plan_meets_the_plants_equations_and_its_criteria_estimate",
    "test_trajopt::test_pendubot_tracked_run_swings_up_under_the_dfki_rules",
    "test_trajopt::test_plan_satisfies_the_plants_equations",
    "test_trajopt::test_without_a_plan_the_lqr_runs_from_the_start",
)


def _compile_entries():
    from pathlib import Path

    here = Path(__file__).resolve().parent
    modules, tests = set(), set()
    for entry in COMPILE:
        mod, _, name = entry.partition("::")
        path = here / f"{mod}.py"
        if not path.exists() or (name and f"def {name.split('::')[-1]}(" not in path.read_text(encoding="utf-8")):
            raise pytest.UsageError(f"tests/conftest.py COMPILE: {entry!r} names no test")
        (tests if name else modules).add(entry)
    return modules, tests


def pytest_collection_modifyitems(config, items):
    modules, tests = _compile_entries()
    for item in items:
        mod = item.path.stem
        name = item.nodeid.split("::", 1)[-1].split("[", 1)[0]
        if mod in modules or f"{mod}::{name}" in tests:
            item.add_marker(pytest.mark.compile)


# ---- the list kept true: a test outside it that runs a compiled loop fails ----------------------

#: Where a run asks for its compiled loop or environment step: ``dipc.loop.loop_module``, and
#: ``step_module`` under the name each module of ``dipc.envs`` imported it by (its callers look
#: the name up at each call). ``_ran`` collects the modules a test asked for in this process, in
#: its setup and its call. A test that runs them only in a child process is not seen.
_ran: list[str] = []


def _watch(fn):
    def watched(*args, **kwargs):
        mod = fn(*args, **kwargs)
        _ran.append(mod.__name__)
        return mod
    watched.watched = fn
    return watched


def _loop_entries():
    """(module, attribute) of every place a run asks for its loop or environment step."""
    import sys

    import dipc.loop

    yield dipc.loop, "loop_module"
    try:
        import dipc.envs
        from dipc.envs.kernels import step_module
    except ImportError:          # an extra (gymnasium) not installed: its tests skip
        return
    for name, mod in list(sys.modules.items()):
        if name.startswith("dipc.envs.") and getattr(mod, "step_module", None) is step_module:
            yield mod, "step_module"


def pytest_sessionstart(session):
    if _current["controller"]:     # pytest-xdist's controller runs no test: no package import
        return
    for mod, attr in list(_loop_entries()):
        if not hasattr(getattr(mod, attr), "watched"):
            setattr(mod, attr, _watch(getattr(mod, attr)))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    _ran.clear()
    return (yield)


#: the fixtures (their definitions) that ran a loop when they were made, and that loop: a test
#: that uses one runs it too, whichever test made it first (a module's fixture is made once)
_loop_fixtures: dict = {}


@pytest.hookimpl(wrapper=True)
def pytest_fixture_setup(fixturedef, request):
    before = len(_ran)
    result = yield
    if len(_ran) > before:
        _loop_fixtures[fixturedef] = _ran[before]
    return result


def _loop_of(item) -> str | None:
    """A compiled loop ``item`` ran (the first by name) or got from a fixture, else None."""
    if _ran:
        return sorted(set(_ran))[0]
    info = getattr(item, "_fixtureinfo", None)
    used = [fd for chain in (info.name2fixturedefs.values() if info is not None else ())
            for fd in chain]
    # and those it took by name (request.getfixturevalue), which the collection did not list
    used += list(getattr(getattr(item, "_request", None), "_fixture_defs", {}).values())
    return next((_loop_fixtures[fd] for fd in used if fd in _loop_fixtures), None)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    result = yield
    loop = _loop_of(item)
    if loop is not None and item.get_closest_marker("compile") is None:
        pytest.fail(f"tests/conftest.py COMPILE: {item.nodeid} runs the compiled loop {loop} "
                    "(numba compiles it on a cold cache: the quick subset would not be quick): "
                    "add the test to COMPILE", pytrace=False)
    return result


# ---- where the suite's time goes: DIPC_COMPILE_LOG=<file> ---------------------------------------

#: With ``DIPC_COMPILE_LOG`` set, every numba compile (a cache miss: a load from numba's cache is
#: not one) is appended to that file as a JSON line naming the test that caused it, the
#: function's module (a rendered loop's name says its plant, controller and flags), its seconds
#: including the kernels it compiled on the way (``incl``) and without them (``excl``).
#: Cache hits are lines with ``load`` seconds; FILE.tests gets a line per test (its process,
#: start and wall seconds). ``python tests/_compile_log.py FILE`` sums them per module and per
#: test file.
_COMPILE_LOG = os.environ.get("DIPC_COMPILE_LOG")
_current = {"test": "collect"}


def _append(path: str, row: dict) -> None:
    import json

    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps(row) + "\n")


def pytest_configure(config):
    # pytest-xdist's controller hears every worker's test start and end too: it logs nothing
    _current["controller"] = (getattr(config.option, "numprocesses", None) not in (None, 0)
                              and not hasattr(config, "workerinput"))


def pytest_runtest_logstart(nodeid, location):
    _current["test"] = nodeid
    _current["t0"] = __import__("time").time()


def pytest_runtest_logfinish(nodeid, location):
    if _COMPILE_LOG and not _current["controller"]:   # one line per test: process, start, wall
        wall = __import__("time").time() - _current["t0"]
        _append(_COMPILE_LOG + ".tests", {"test": nodeid, "start": _current["t0"],
                                          "worker": os.environ.get("PYTEST_XDIST_WORKER", "main"),
                                          "wall": round(wall, 3)})


def _install_compile_log(path: str) -> None:
    import threading
    import time

    from numba.core import event

    stack = threading.local()
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")

    class _Log(event.Listener):
        def on_start(self, ev):
            getattr(stack, "s", None) or setattr(stack, "s", [])
            stack.s.append([time.perf_counter(), 0.0])

        def on_end(self, ev):
            t0, inner = stack.s.pop()
            incl = time.perf_counter() - t0
            if stack.s:
                stack.s[-1][1] += incl
            py = ev.data["dispatcher"].py_func
            row = {"test": _current["test"], "worker": worker, "pid": os.getpid(), "t": time.time(),
                   "module": py.__module__, "func": py.__qualname__,
                   "sig": str(ev.data["args"])[:200], "incl": round(incl, 3),
                   "excl": round(incl - inner, 3), "depth": len(stack.s)}
            _append(path, row)

    event.register("numba:compile", _Log())

    from numba.core import caching

    load = caching.Cache.load_overload

    def logged_load(self, sig, target_context):   # a hit of numba's cache: "load" seconds
        t0 = time.perf_counter()
        got = load(self, sig, target_context)
        if got is not None:
            row = {"test": _current["test"], "worker": worker, "pid": os.getpid(),
                   "t": time.time(), "module": self._py_func.__module__,
                   "func": self._py_func.__qualname__, "load": round(time.perf_counter() - t0, 3)}
            _append(path, row)
        return got

    caching.Cache.load_overload = logged_load


if _COMPILE_LOG:
    _install_compile_log(_COMPILE_LOG)
