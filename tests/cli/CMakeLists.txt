# Command-line behaviour: exit codes and messages of the executables, and the tools/ scripts.
set(EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expect.sh)
set(CTL $<TARGET_FILE:walkerctl>)
set(CFG ${PROJECT_SOURCE_DIR}/config/walkerd.toml)

add_test(NAME cli.scenario_ellipse_json
         COMMAND ${EXPECT} 0 "\"fell\": false" -- ${CTL} scenario ellipse --config ${CFG}
                 --seconds 10 --json)
add_test(NAME cli.scenario_fall_reports_the_fall
         COMMAND ${EXPECT} 0 "patient: FELL - balance lost at" -- ${CTL} scenario fall
                 --config ${CFG} --seconds 60 --seed 3 --set pacing.enabled=false
                 --set supervisor.fall_guard=false)
add_test(NAME cli.scenario_missing_config_exits_2
         COMMAND ${EXPECT} 2 "/nonexistent.toml: cannot open" -- ${CTL} scenario ellipse
                 --config /nonexistent.toml)
add_test(NAME cli.scenario_bad_value_names_the_key
         COMMAND ${EXPECT} 2 "robot.robot_mass_kg" -- ${CTL} scenario ellipse --config ${CFG}
                 --set robot.robot_mass_kg=-5.0)
add_test(NAME cli.scenario_unknown_name_exits_2
         COMMAND ${EXPECT} 2 "unknown scenario \"spiral\"" -- ${CTL} scenario spiral
                 --config ${CFG})
add_test(NAME cli.scenario_unknown_controller_exits_2
         COMMAND ${EXPECT} 2 "unknown controller" -- ${CTL} scenario ellipse --config ${CFG}
                 --controller pid)

# The demo's plot: telemetry from a short run drawn to PNG with Debian's matplotlib.
add_test(NAME cli.plot_run_writes_png
         COMMAND sh -c "${CTL} scenario fall --config ${CFG} --seconds 30 --seed 4 \
           --set sim.incoordination.earliest_s=5.0 --set sim.incoordination.latest_s=6.0 \
           --telemetry plot_test.csv >/dev/null && \
           /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/plot_run.py plot_test.csv -o plot_test.png \
           && test -s plot_test.png"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# walkerctl qp-solve (issue 3): the SPEC §6 JSON format, statuses and exit codes.
set(QPDATA ${PROJECT_SOURCE_DIR}/tests/data/qp)
add_test(NAME cli.qp_solve_projection
         COMMAND ${EXPECT} 0 "x 1 0.25 0.75" -- ${CTL} qp-solve ${QPDATA}/projection.json)
add_test(NAME cli.qp_solve_json_output
         COMMAND ${EXPECT} 0 "\"status\": \"optimal\"" -- ${CTL} qp-solve
                 ${QPDATA}/projection.json --json)
add_test(NAME cli.qp_solve_infeasible_exits_1
         COMMAND ${EXPECT} 1 "status infeasible" -- ${CTL} qp-solve ${QPDATA}/infeasible.json)
add_test(NAME cli.qp_solve_indefinite_is_reported
         COMMAND ${EXPECT} 2 "status not_convex" -- ${CTL} qp-solve ${QPDATA}/indefinite.json)
add_test(NAME cli.qp_solve_malformed_json_names_the_position
         COMMAND ${EXPECT} 2 "malformed.json: .*parse error at line 2, column 6" -- ${CTL}
                 qp-solve ${QPDATA}/malformed.json)
add_test(NAME cli.qp_solve_missing_file_exits_2
         COMMAND ${EXPECT} 2 "nonexistent.json: cannot open" -- ${CTL} qp-solve
                 /nonexistent.json)
add_test(NAME cli.scenario_mpc_ellipse
         COMMAND ${EXPECT} 0 "\"controller_faults\": 0" -- ${CTL} scenario ellipse --config
                 ${CFG} --controller mpc --seconds 10 --json)
add_test(NAME cli.scenario_dump_qp_is_solvable_again
         COMMAND sh -c "rm -rf dump_qp && ${CTL} scenario ellipse --config ${CFG} \
           --controller mpc --seconds 0.5 --dump-qp dump_qp >/dev/null && \
           test $(ls dump_qp | wc -l) -ge 50 && ${CTL} qp-solve --warm dump_qp/qp_000049.json"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli.scenario_dump_qp_is_solvable_again PROPERTIES
                     PASS_REGULAR_EXPRESSION "status optimal")
add_test(NAME cli.scenario_dump_qp_needs_mpc
         COMMAND ${EXPECT} 2 "--dump-qp needs --controller mpc" -- ${CTL} scenario ellipse
                 --config ${CFG} --seconds 1 --dump-qp dump_unused)

# Active training (issue 7): the documented --json form, SIGKILL between repetitions, a learning
# file from another repetition length, the paper's figures, and bad input.
set(CHECK_ACTIVE ${CMAKE_CURRENT_SOURCE_DIR}/check_active.py)
add_test(NAME cli.scenario_active_json_has_the_documented_form
         COMMAND /usr/bin/python3 ${CHECK_ACTIVE} json ${CTL} ${CFG})
add_test(NAME cli.scenario_active_sigkill_between_repetitions_loses_no_learning
         COMMAND /usr/bin/python3 ${CHECK_ACTIVE} kill ${CTL} ${CFG}
                 ${CMAKE_CURRENT_BINARY_DIR}/active_kill)
add_test(NAME cli.scenario_active_refuses_a_learning_file_from_another_length
         COMMAND sh -c "rm -f other.ilc other.ilc.refused && \
           ${CTL} scenario active --config ${CFG} --iterations 1 --learning other.ilc \
             --set active.repetition_s=10.0 >/dev/null 2>&1 && \
           ${EXPECT} 0 'other.ilc refused: it was learned on a repetition of 1000 samples, this one has 2000' \
             -- ${CTL} scenario active --config ${CFG} --iterations 1 --learning other.ilc"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.scenario_active_plot_draws_paper_figures_1_to_5
         COMMAND sh -c "rm -rf active_plot && \
           ${CTL} scenario active --config ${CFG} --iterations 3 --compare tracking \
             --plot active_plot >/dev/null && \
           for f in fig1_path fig2_convergence fig3_velocity_x fig4_velocity_y \
             fig5_velocity_theta; do test -s active_plot/$f.png || exit 1; done"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.scenario_active_unknown_compare_controller_exits_2
         COMMAND ${EXPECT} 2 "unknown controller \"pid\"" -- ${CTL} scenario active
                 --config ${CFG} --iterations 1 --compare pid)
add_test(NAME cli.scenario_active_zero_iterations_exits_2
         COMMAND ${EXPECT} 2 "iterations" -- ${CTL} scenario active --config ${CFG}
                 --iterations 0)

# walkerctl psr (issue 5): walk-forward PSR evaluation of a telemetry file, bad input by name.
add_test(NAME cli.psr_json_on_scenario_telemetry
         COMMAND sh -c "${CTL} scenario ellipse --config ${CFG} --seconds 20 --seed 5 \
           --telemetry psr_test.csv >/dev/null && \
           ${PROJECT_SOURCE_DIR}/tests/cli/expect.sh 0 \
           '^\\{\"tau_samples\":[0-9]+,\"tau_s\":[0-9.e-]+,\"k\":[0-9]+,\"horizons\":\\[\\{\"h_s\":0.1,\"rmse\":\\{\"psr\":[0-9.e-]+,\"persistence\":[0-9.e-]+,\"constant_velocity\":[0-9.e-]+,\"ar2\":[0-9.e-]+\\}\\},\\{\"h_s\":0.2,.*\\{\"h_s\":0.3,' \
           -- ${CTL} psr --csv psr_test.csv --x imu_wx --y patient_meas_vx --rate 100 \
           --config ${CFG} --json"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.psr_missing_column_is_named_exit_2
         COMMAND sh -c "${CTL} scenario ellipse --config ${CFG} --seconds 2 \
           --telemetry psr_missing.csv >/dev/null && \
           ${PROJECT_SOURCE_DIR}/tests/cli/expect.sh 2 'no column \"imu_gq\"' \
           -- ${CTL} psr --csv psr_missing.csv --x imu_gq --y patient_meas_vx --rate 100 \
           --config ${CFG}"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.psr_constant_series_is_not_enough_information
         COMMAND sh -c "awk 'BEGIN { print \"t_s,w,v\"; for (i = 0; i < 3000; i++) \
           printf \"%g,%g,0.25\\n\", i / 100, sin(i / 10) }' > psr_constant.csv && \
           ${PROJECT_SOURCE_DIR}/tests/cli/expect.sh 2 'not enough information: the predicted series is constant' \
           -- ${CTL} psr --csv psr_constant.csv --x w --y v --rate 100 --config ${CFG}"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.psr_short_series_is_not_enough_information
         COMMAND sh -c "awk 'BEGIN { print \"w,v\"; for (i = 0; i < 20; i++) \
           printf \"%g,%g\\n\", sin(i), cos(i) }' > psr_short.csv && \
           ${PROJECT_SOURCE_DIR}/tests/cli/expect.sh 2 'not enough information: 20 samples' \
           -- ${CTL} psr --csv psr_short.csv --x w --y v --rate 100 --config ${CFG}"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.psr_nan_rows_are_dropped_and_counted
         COMMAND sh -c "awk 'BEGIN { print \"w,v\"; for (i = 0; i < 3000; i++) \
           printf \"%s,%g\\n\", (i % 500 == 7 ? \"nan\" : sprintf(\"%g\", cos(i / 8))), sin(i / 8) }' \
           > psr_nan.csv && ${PROJECT_SOURCE_DIR}/tests/cli/expect.sh 0 '2994 samples \\(6 dropped as non-finite\\)' \
           -- ${CTL} psr --csv psr_nan.csv --x w --y v --rate 100 --config ${CFG}"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.psr_bad_where_is_refused_exit_2
         COMMAND ${EXPECT} 2 "--where \"patient_phase~0\": expected" -- ${CTL} psr
                 --csv ${CFG} --x a --y b --rate 100 --config ${CFG} --where patient_phase~0)

# Independent numpy cross-check of the mutual information on Lorenz x (τ = 0.16–0.18 for 16–64
# bins), and the Fig. 8–10 plot — only where Debian's numpy / matplotlib are installed.
execute_process(COMMAND /usr/bin/python3 -c "import numpy" RESULT_VARIABLE WALKER_NO_NUMPY
                OUTPUT_QUIET ERROR_QUIET)
if(WALKER_NO_NUMPY EQUAL 0)
  add_test(NAME cli.psr_mutual_information_matches_numpy_on_lorenz
           COMMAND ${EXPECT} 0 "\"ok\": true" -- /usr/bin/python3
                   ${PROJECT_SOURCE_DIR}/tools/psr_mi_check.py --walkerctl ${CTL} --config ${CFG}
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/psr_mi_check)
  add_test(NAME cli.plot_psr_writes_png
           COMMAND sh -c "${CTL} scenario fall --config ${CFG} --seconds 30 --seed 4 \
             --set sim.incoordination.earliest_s=15.0 --set sim.incoordination.latest_s=16.0 \
             --telemetry plot_psr.csv >/dev/null && /usr/bin/python3 \
             ${PROJECT_SOURCE_DIR}/tools/plot_psr.py plot_psr.csv -o plot_psr.png \
             --walkerctl ${CTL} --config ${CFG} && test -s plot_psr.png"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()

# walkerctl eval-fall. Bad input needs no dataset; the runs on real trials use the SisFall data
# beside the project (never committed: a few trials are extracted to the build tree at test time).
add_test(NAME cli.eval_fall_missing_data_exits_2
         COMMAND ${EXPECT} 2 "/nonexistent/sisfall: not a directory" -- ${CTL} eval-fall
                 --data /nonexistent/sisfall --model ${PROJECT_SOURCE_DIR}/config/fall_model.bin)
add_test(NAME cli.eval_fall_truncated_model_exits_2_naming_it
         COMMAND ${EXPECT} 2 "truncated.bin: truncated: 1000 bytes" -- sh -c
                 "head -c 1000 ${PROJECT_SOURCE_DIR}/config/fall_model.bin > truncated.bin && \
                  ${CTL} eval-fall --data . --model truncated.bin"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.eval_fall_empty_folder_exits_2
         COMMAND ${EXPECT} 2 "no SisFall trials under" -- sh -c
                 "mkdir -p empty_sisfall && ${CTL} eval-fall --data empty_sisfall \
                  --model ${PROJECT_SOURCE_DIR}/config/fall_model.bin"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

set(WALKER_SISFALL_DIR ${PROJECT_SOURCE_DIR}/../shared/data/sisfall CACHE PATH
    "SisFall archives (SUBJECT.tar.xz) for the eval-fall tests")
if(EXISTS ${WALKER_SISFALL_DIR}/SE02.tar.xz AND EXISTS ${WALKER_SISFALL_DIR}/SA01.tar.xz)
  # One whole archive, read directly: the JSON object of the issue, one entry per trial.
  add_test(NAME cli.eval_fall_archive_json
           COMMAND ${EXPECT} 0
                   "^\\{\"trials\":48,\"falls\":0,\"adls\":48,\"tp\":0,\"fp\":[0-9]+,\"fn\":0,\"tn\":[0-9]+,\"precision\":[0-9.e-]+,\"sensitivity\":0\\.0,\"specificity\":[0-9.e-]+,\"f1\":[0-9.e-]+,\"lead_time_s\":\\{\"mean\":[0-9.e-]+,\"median\":[0-9.e-]+,\"min\":[0-9.e-]+,\"p10\":[0-9.e-]+,\"p25\":[0-9.e-]+,\"p75\":[0-9.e-]+,\"p90\":[0-9.e-]+\\},\"per_activity\":\\{\"D01\":\\{.*\"name\":\"walking slowly\"\\}.*\"per_trial\":\\[\\{\"file\":\"D01_SE02_R01.txt\",\"alarm_onsets_s\":\\["
                   -- ${CTL} eval-fall --data ${WALKER_SISFALL_DIR} --subjects SE02 --json
                   --model ${PROJECT_SOURCE_DIR}/config/fall_model.bin)
  # Issue 21: the CAUTION tier beside FALL_GUARD's, with its own per-trial onsets.
  add_test(NAME cli.eval_fall_json_has_both_tiers
           COMMAND ${EXPECT} 0
                   "\"caution\":\\{\"trials\":48,\"falls\":0,\"adls\":48,.*\"per_activity\":\\{\"D01\".*\"alarm_onsets_s\":\\[[^]]*\\],\"caution_onsets_s\":\\["
                   -- ${CTL} eval-fall --data ${WALKER_SISFALL_DIR} --subjects SE02 --json
                   --model ${PROJECT_SOURCE_DIR}/config/fall_model.bin)
  # A subject folder of plain .txt trials, one with a malformed line: reported with file and
  # line, and the evaluation goes on to the totals.
  set(SISFALL_SUBSET "rm -rf subset && mkdir -p subset && \
      tar -xJf ${WALKER_SISFALL_DIR}/SA01.tar.xz -C subset SA01/F01_SA01_R01.txt \
          SA01/D07_SA01_R01.txt SA01/desktop.ini && \
      sed -i '17s/.*/17,garbage;/' subset/SA01/F01_SA01_R01.txt && \
      ${CTL} eval-fall --data subset --model ${PROJECT_SOURCE_DIR}/config/fall_model.bin")
  add_test(NAME cli.eval_fall_reports_a_malformed_line_with_file_and_line
           COMMAND ${EXPECT} 0 "subset/SA01/F01_SA01_R01.txt:17: malformed line" --
                   sh -c "${SISFALL_SUBSET}"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME cli.eval_fall_goes_on_to_the_totals_after_a_malformed_line
           COMMAND ${EXPECT} 0 "total: 2 trials \\(1 falls, 1 ADLs\\)" --
                   sh -c "${SISFALL_SUBSET}"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(cli.eval_fall_reports_a_malformed_line_with_file_and_line
                       cli.eval_fall_goes_on_to_the_totals_after_a_malformed_line
                       PROPERTIES RESOURCE_LOCK sisfall_subset)
else()
  message(STATUS "SisFall data not found in ${WALKER_SISFALL_DIR}: eval-fall data tests skipped")
endif()

# --- Issue 6: walkersim and the HAL over real pseudo-terminals and UDP --------------------------
set(WALKERSIM_CHECK ${CMAKE_CURRENT_SOURCE_DIR}/walkersim_hal_check.sh)
set(BIN $<TARGET_FILE_DIR:walkerctl>)
# Acceptance: 400 Hz IMU over the pty for 60 s, no sample lost (counted from the IMU's own time
# packets), nothing corrupt; UDP and SLCAN links clean; the tracking controller closed through
# all three protocols (its error is reported, not judged: on this shared 2-core machine the
# loop is sometimes stalled for hundreds of ms, which the drives' watchdog rightly punishes).
add_test(NAME cli.walkersim_60s_imu_loses_no_sample
         COMMAND ${WALKERSIM_CHECK} ${BIN} ${CFG} 60
                 "c['imu']['lost'] == 0 and c['imu']['gaps'] == 0 and c['imu']['checksum_errors'] == 0 and c['imu']['incomplete_samples'] <= 1 and c['imu']['samples'] >= 23990 and c['udp']['rejected']['bad_crc'] == 0 and c['udp']['accepted'] >= 11900 and c['can']['error_frames'] == 0 and c['can']['feedback'] >= 5900")
set_tests_properties(cli.walkersim_60s_imu_loses_no_sample PROPERTIES TIMEOUT 120)
# Acceptance: with 1 % of IMU cycles preceded by garbage, every good packet is still decoded.
add_test(NAME cli.walkersim_imu_garbage_1pct_every_good_packet_decoded
         COMMAND ${WALKERSIM_CHECK} ${BIN} ${CFG} 10
                 "c['imu']['lost'] == 0 and c['imu']['gaps'] == 0 and s['imu']['garbage_bursts'] > 10 and c['imu']['resyncs'] > 0 and c['imu']['samples'] >= 3990"
                 --set walkersim.faults.imu_garbage_probability=0.01)
add_test(NAME cli.walkersim_imu_drops_are_counted_as_lost
         COMMAND ${WALKERSIM_CHECK} ${BIN} ${CFG} 3
                 "c['imu']['lost'] > 0 and c['imu']['gaps'] == c['imu']['lost']"
                 --set walkersim.faults.imu_drop_probability=0.02)
add_test(NAME cli.walkersim_udp_loss_duplication_reordering_are_refused_and_counted
         COMMAND ${WALKERSIM_CHECK} ${BIN} ${CFG} 3
                 "c['udp']['rejected']['replayed'] > 0 and c['udp']['rejected']['out_of_order'] > 0 and s['udp']['lost'] > 0 and c['udp']['accepted'] + c['udp']['rejected']['replayed'] + c['udp']['rejected']['out_of_order'] == c['udp']['received']"
                 --set walkersim.faults.udp_loss_probability=0.05
                 --set walkersim.faults.udp_duplicate_probability=0.05
                 --set walkersim.faults.udp_reorder_probability=0.05)
add_test(NAME cli.walkersim_can_error_replies_reach_the_slcan_bus
         COMMAND ${WALKERSIM_CHECK} ${BIN} ${CFG} 3
                 "c['can']['error_frames'] > 0 and c['can']['error_frames'] == s['can']['error_replies']"
                 --set walkersim.faults.can_error_probability=0.05)
add_test(NAME cli.walkersim_bad_fault_value_names_the_key
         COMMAND ${EXPECT} 2 "walkersim.faults.udp_loss_probability: must be >= 0 and <= 1, got 1.5" --
                 $<TARGET_FILE:walkersim> --config ${CFG} --seconds 1
                 --set walkersim.faults.udp_loss_probability=1.5)
add_test(NAME cli.hal_check_missing_imu_device_names_it
         COMMAND ${EXPECT} 1 "hal.imu.device: /dev/ttyWALKER_MISSING: No such file or directory" --
                 ${CTL} hal-check --config ${CFG} --seconds 1
                 --set "hal.imu.device=\"/dev/ttyWALKER_MISSING\""
                 --set "hal.udp.authentication=\"none\"")
add_test(NAME cli.hal_check_sim_runs_the_loop_through_the_protocols
         COMMAND ${EXPECT} 0 "\"lost\": 0" -- ${CTL} hal-check --config ${CFG} --sim --seconds 5
                 --json)
# `lost` is a count across the IMU clock's midnight, and null only without time packets (the two
# read the same once: found by another maker's IMU, whose clock is the time of day).
add_test(NAME cli.hal_check_counts_lost_samples_across_the_imus_midnight
         COMMAND ${EXPECT} 0 "samples \\([0-9.]+ Hz\\), lost 0, checksum" -- ${CTL} hal-check
                 --config ${CFG} --sim --seconds 6 --set walkersim.imu_clock_start_s=86397.0)
add_test(NAME cli.hal_check_without_imu_time_packets_says_so
         COMMAND ${EXPECT} 0 "lost unknown \\(the IMU sends no 0x50 time packets\\)" --
                 ${CTL} hal-check --config ${CFG} --sim --seconds 2
                 --set walkersim.imu_time_packets=false)
# Peers nobody here wrote: canmatrix reads config/walker.dbc and must agree with our codec bit
# for bit; python-can + canmatrix drive walkersim's simulated drives over its SLCAN pty.
add_test(NAME cli.canmatrix_agrees_with_the_codec_on_walker_dbc
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/interop/canmatrix_dbc.py ${CTL}
                 ${PROJECT_SOURCE_DIR}/config/walker.dbc)
add_test(NAME cli.python_can_and_canmatrix_drive_walkersim_over_slcan
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/python_can_walkersim.sh $<TARGET_FILE:walkersim> ${CFG}
                 ${PROJECT_SOURCE_DIR}/config/walker.dbc)
set_tests_properties(cli.canmatrix_agrees_with_the_codec_on_walker_dbc
                     cli.python_can_and_canmatrix_drive_walkersim_over_slcan
                     PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME cli.can_frame_bad_input_exits_2
         COMMAND ${EXPECT} 2 "WheelCommand takes 4 values, got 2" -- ${CTL} can-frame encode
                 WheelCommand 1 2)

# The real SocketCAN test: Debian's kernel in qemu (TCG), vcan0, this build's test_socketcan and
# python-can's socketcan interface inside (tests/vm/run-socketcan-vm.sh). Skipped, saying why,
# when qemu / busybox-static / kmod are missing or the kernel cannot be fetched.
add_test(NAME vm.socketcan_tests_and_python_can_inside_qemu
         COMMAND ${PROJECT_SOURCE_DIR}/tests/vm/run-socketcan-vm.sh ${PROJECT_BINARY_DIR})
set_tests_properties(vm.socketcan_tests_and_python_can_inside_qemu
                     PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# --- Issue 11: the Debian package and the systemd unit ------------------------------------------
# `make package`'s .deb installed with apt-get into a scratch root (a copy-on-write overlay of this
# system in a private mount namespace; the host is untouched): exact file list, computed Depends,
# user and group, conffiles, the model where the config expects it, the unit verifying without a
# line of output and exposure <= 2.0, purge; again without systemd-sysusers. Skipped, saying why,
# without root, mount namespaces or the Debian tools.
add_test(NAME pkg.deb_installs_verifies_and_purges_in_a_scratch_root
         COMMAND ${PROJECT_SOURCE_DIR}/tests/pkg/check_package.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION} ${CMAKE_CPACK_COMMAND})
set_tests_properties(pkg.deb_installs_verifies_and_purges_in_a_scratch_root PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 300
                     REQUIRED_FILES "$<TARGET_FILE:walkerd>;$<TARGET_FILE:walkerctl>;$<TARGET_FILE:walkersim>")
# --- Issue 20: the package booted under a real systemd ------------------------------------------
# tests/pkg/system_test.py: `make package`'s .deb installed with apt into a Debian 12 root booted
# with systemd-nspawn (the root debootstrap'ed once, cached in /var/cache/walkerd-system-test),
# walkersim inside as the HIL peer, the shipped unit driven as an operator would: start/READY,
# walkerctl by group, reload, stop in TRACK, the system calls against SystemCallFilter=, SIGSEGV,
# the watchdog, exit 2, journald priorities, systemd-analyze security. About 2 min with the root
# cached; building the root adds a few minutes once. Skipped, saying why, without root,
# systemd-nspawn, debootstrap (for a root not yet cached) or the Debian archive.
add_test(NAME pkg.system_test_boots_the_package_under_systemd
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/pkg/system_test.py
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION}
                 ${CMAKE_CPACK_COMMAND})
set_tests_properties(pkg.system_test_boots_the_package_under_systemd PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 1500 RUN_SERIAL TRUE
                     REQUIRED_FILES "$<TARGET_FILE:walkerd>;$<TARGET_FILE:walkerctl>;$<TARGET_FILE:walkersim>")
# --- Issue 11: walkerctl's daemon commands against the real ControlServer ---------------------
# control_test_server runs a ControlServer with a canned handler on a socket, runs the command
# given after "--", then prints the server's counters and exits with the command's status.
# Issue 22: a sensor address that does not parse stops walkerd before anything opens.
add_test(NAME cli.walkerd_bad_sensor_address_exits_2
         COMMAND ${EXPECT} 2 "hal.udp.camera: must be the sensor's IPv4 address" --
                 $<TARGET_FILE:walkerd> --config ${CFG} --set "hal.udp.camera=\"cam\"")

# udp-flood: the paced flood of tools/udp_flood_figures.py (issue 22); a test tool, not installed.
add_executable(udp-flood udp_flood.cpp)
target_link_libraries(udp-flood PRIVATE walker_hal CLI11::CLI11)
walker_target_defaults(udp-flood)

add_executable(control_test_server control_test_server.cpp)
target_link_libraries(control_test_server PRIVATE walker_app)
walker_target_defaults(control_test_server)
set(CTLSRV $<TARGET_FILE:control_test_server>)
set(SOCKDIR ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.daemon_status_renders_the_reply_as_indented_lines
         COMMAND ${EXPECT} 0 "^  cycles: 4242$" -- ${CTLSRV} ${SOCKDIR}/status.sock --
                 ${CTL} --socket ${SOCKDIR}/status.sock status)
add_test(NAME cli.daemon_status_text_has_nested_objects_and_inline_arrays
         COMMAND sh -c "out=$(${CTLSRV} ${SOCKDIR}/render.sock -- ${CTL} status \
           --socket ${SOCKDIR}/render.sock) && printf '%s\\n' \"$out\" && \
           printf '%s\\n' \"$out\" | grep -qx 'mode: IDLE' && \
           printf '%s\\n' \"$out\" | grep -qx 'fall:' && \
           printf '%s\\n' \"$out\" | grep -qx '  probability: 0.02' && \
           printf '%s\\n' \"$out\" | grep -qx 'histogram_us: \\[1, 2, 3\\]' && \
           printf '%s\\n' \"$out\" | grep -qx 'faults: \\[\\]' && \
           ! printf '%s\\n' \"$out\" | grep -q '^ok'")
add_test(NAME cli.daemon_status_json_prints_the_reply_as_is
         COMMAND ${EXPECT} 0 "^\\{\"ok\":true,\"mode\":\"IDLE\",\"armed\":false,\"loop\":\\{" --
                 ${CTLSRV} ${SOCKDIR}/json.sock -- ${CTL} --socket ${SOCKDIR}/json.sock status
                 --json)
add_test(NAME cli.daemon_mode_track_then_status_shows_track
         COMMAND ${EXPECT} 0 "^mode: TRACK$" -- ${CTLSRV} ${SOCKDIR}/mode.sock -- sh -c
                 "${CTL} --socket ${SOCKDIR}/mode.sock mode track >/dev/null && \
                  ${CTL} --socket ${SOCKDIR}/mode.sock arm >/dev/null && \
                  ${CTL} --socket ${SOCKDIR}/mode.sock status")
# Without a file, `walkerctl telemetry` asks the daemon which file it writes (here the canned
# server's, which does not exist on this machine: the error names it).
add_test(NAME cli.daemon_ping_and_telemetry
         COMMAND ${EXPECT} 1 "/var/lib/walkerd/telemetry.csv" -- ${CTLSRV}
                 ${SOCKDIR}/ping.sock -- sh -c "${CTL} --socket ${SOCKDIR}/ping.sock ping | \
                 grep -qx 'pong: true' && ${CTL} --socket ${SOCKDIR}/ping.sock telemetry")
add_test(NAME cli.daemon_refused_request_exits_1_with_the_daemons_error
         COMMAND ${EXPECT} 1 "walkerctl: walkerd refused \"reset-fault\": no fault is latched" --
                 ${CTLSRV} ${SOCKDIR}/refuse.sock -- ${CTL} --socket ${SOCKDIR}/refuse.sock
                 reset-fault)
add_test(NAME cli.daemon_malformed_request_exits_2_and_is_counted_as_garbage
         COMMAND sh -c "out=$(${EXPECT} 2 'walkerctl: walkerd refused \"jump\": unknown request \"jump\"' \
           -- ${CTLSRV} ${SOCKDIR}/garbage.sock -- ${CTL} --socket ${SOCKDIR}/garbage.sock \
           request jump) && printf '%s\\n' \"$out\" | grep -q 'closed_garbage=1 '")
add_test(NAME cli.daemon_monitor_prints_plain_reports_when_not_a_terminal
         COMMAND sh -c "out=$(${CTLSRV} ${SOCKDIR}/monitor.sock -- ${CTL} monitor --count 3 \
           --interval 0.01 --socket ${SOCKDIR}/monitor.sock) && printf '%s\\n' \"$out\" && \
           test $(printf '%s\\n' \"$out\" | grep -c '^--- [0-9][0-9]:') -eq 3 && \
           test $(printf '%s\\n' \"$out\" | grep -cx 'mode: IDLE') -eq 3 && \
           ! printf '%s\\n' \"$out\" | grep -q \"$(printf '\\033')\"")
add_test(NAME cli.daemon_socket_comes_from_the_config
         COMMAND sh -c "printf '[daemon]\\ncontrol_socket = \"%s\"\\n' ${SOCKDIR}/config.sock \
           > daemon_socket.toml && ${EXPECT} 0 '^pong: true$' -- ${CTLSRV} \
           ${SOCKDIR}/config.sock -- ${CTL} ping --config daemon_socket.toml"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.daemon_missing_config_exits_2
         COMMAND ${EXPECT} 2 "/nonexistent.toml: cannot open" -- ${CTL} status
                 --config /nonexistent.toml)
add_test(NAME cli.daemon_non_string_socket_key_exits_2_naming_it
         COMMAND sh -c "printf '[daemon]\\ncontrol_socket = 5\\n' > daemon_bad_socket.toml && \
           ${EXPECT} 2 'daemon_bad_socket.toml: daemon.control_socket: expected a non-empty string' \
           -- ${CTL} status --config daemon_bad_socket.toml"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.daemon_not_running_names_the_socket
         COMMAND ${EXPECT} 1
                 "^walkerctl: walkerd is not running \\(no control socket at /nonexistent/walkerd/control.sock\\)$"
                 -- ${CTL} --socket /nonexistent/walkerd/control.sock status)
add_test(NAME cli.daemon_stale_socket_file_is_not_running
         COMMAND sh -c "rm -f stale.sock && /usr/bin/python3 -c \"import socket; \
           socket.socket(socket.AF_UNIX).bind('stale.sock')\" && ${EXPECT} 1 \
           'walkerd is not running \\(nothing listens on the control socket at stale.sock\\)' \
           -- ${CTL} ping --socket stale.sock"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.daemon_second_server_on_the_socket_names_the_holder
         COMMAND ${EXPECT} 1 "held.sock is held by control_test_se \\(pid [0-9]+\\)" -- ${CTLSRV}
                 ${SOCKDIR}/held.sock -- ${CTLSRV} ${SOCKDIR}/held.sock -- true)
add_test(NAME cli.daemon_socket_option_with_another_command_exits_2
         COMMAND ${EXPECT} 2 "--socket: can-frame does not take it \\(status, ping, arm, disarm, reset-fault, mode, inject, mark, request, monitor, telemetry do\\)"
                 -- ${CTL} --socket /tmp/x.sock can-frame encode WheelCommand 1 2 3 4)
# Issue 20: the global options (--config, --socket, --timeout, --json) before the command's name
# as after it — each in both places, reaching the command's own option (its checks too).
set(GLOBAL_TOML "printf '[daemon]\\ncontrol_socket = \"%s\"\\n' ${SOCKDIR}/global_config.sock > global_config.toml")
foreach(position before after)
  if(position STREQUAL "before")
    set(ARM "--config global_config.toml arm")
    set(PING_SOCKET "--socket ${SOCKDIR}/global_socket_${position}.sock ping")
    set(PING_JSON "--json ping --socket ${SOCKDIR}/global_json_${position}.sock")
    set(PING_TIMEOUT "--timeout 0 ping")
    set(SCENARIO "--config /nonexistent.toml scenario ellipse")
  else()
    set(ARM "arm --config global_config.toml")
    set(PING_SOCKET "ping --socket ${SOCKDIR}/global_socket_${position}.sock")
    set(PING_JSON "ping --socket ${SOCKDIR}/global_json_${position}.sock --json")
    set(PING_TIMEOUT "ping --timeout 0")
    set(SCENARIO "scenario ellipse --config /nonexistent.toml")
  endif()
  add_test(NAME cli.global_option_config_${position}_the_command
           COMMAND sh -c "${GLOBAL_TOML} && ${EXPECT} 0 '^armed: true$' -- ${CTLSRV} \
             ${SOCKDIR}/global_config.sock -- ${CTL} ${ARM}"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME cli.global_option_config_${position}_a_scenario
           COMMAND sh -c "${EXPECT} 2 '/nonexistent.toml: cannot open' -- ${CTL} ${SCENARIO}")
  add_test(NAME cli.global_option_socket_${position}_the_command
           COMMAND sh -c "${EXPECT} 0 '^pong: true$' -- ${CTLSRV} \
             ${SOCKDIR}/global_socket_${position}.sock -- ${CTL} ${PING_SOCKET}")
  add_test(NAME cli.global_option_json_${position}_the_command
           COMMAND sh -c "${EXPECT} 0 '^\\{\"ok\":true,\"pong\":true\\}$' -- ${CTLSRV} \
             ${SOCKDIR}/global_json_${position}.sock -- ${CTL} ${PING_JSON}")
  add_test(NAME cli.global_option_timeout_${position}_the_command_is_checked
           COMMAND sh -c "${EXPECT} 2 '--timeout: Value 0 not in range' -- ${CTL} ${PING_TIMEOUT}")
endforeach()
set_tests_properties(cli.global_option_config_before_the_command
                     cli.global_option_config_after_the_command
                     PROPERTIES RESOURCE_LOCK global_config_sock)
add_test(NAME cli.global_option_timeout_before_the_command_waits_that_long
         COMMAND ${EXPECT} 0 "^pong: true$" -- ${CTLSRV} ${SOCKDIR}/global_timeout.sock -- ${CTL}
                 --timeout 5000 ping --socket ${SOCKDIR}/global_timeout.sock)
add_test(NAME cli.global_option_a_command_does_not_take_is_refused_naming_who_does
         COMMAND ${EXPECT} 2 "--json: udp-key does not take it \\(scenario, qp-solve, psr, eval-fall, hal-check, status, ping, arm, disarm, reset-fault, mode, inject, mark, request, monitor do\\)"
                 -- ${CTL} --json udp-key global_refused.key)
add_test(NAME cli.global_option_a_nested_command_does_not_take_is_refused
         COMMAND ${EXPECT} 2 "--config: config check does not take it" -- ${CTL} --config ${CFG}
                 config check ${CFG})
add_test(NAME cli.global_option_given_before_and_after_is_refused
         COMMAND ${EXPECT} 2 "--socket: given both before and after ping: give it once" -- ${CTL}
                 --socket /tmp/a.sock ping --socket /tmp/b.sock)
add_test(NAME cli.daemon_bad_mode_exits_2
         COMMAND ${EXPECT} 2 "fly not in \\{track,active,stop\\}" -- ${CTL} mode fly)
# On a terminal (a pty from util-linux's script), monitor draws its screen in the alternate
# screen, once per poll from the top-left corner, and leaves it at the end; what the canned
# server's status lacks shows as "--" (the screen itself: cli.monitor_in_tmux, test_monitor_screen).
add_test(NAME cli.daemon_monitor_draws_its_screen_on_a_terminal_and_gives_it_back
         COMMAND sh -c "out=$(${CTLSRV} ${SOCKDIR}/tty.sock -- script -qec '${CTL} monitor \
           --count 2 --interval 0.01 --socket ${SOCKDIR}/tty.sock' /dev/null) && \
           printf '%s\\n' \"$out\" | grep -q 'walkerd  IDLE  disarmed  health: --' && \
           test $(printf '%s' \"$out\" | grep -o \"$(printf '\\033')\\[?1049h\" | wc -l) -eq 1 && \
           test $(printf '%s' \"$out\" | grep -o \"$(printf '\\033')\\[?1049l\" | wc -l) -eq 1 && \
           test $(printf '%s' \"$out\" | grep -o \"$(printf '\\033')\\[H\" | wc -l) -eq 3")
# The screen in a real terminal emulator: walkerd --sim in real time, walkerctl monitor in a
# detached 80x24 tmux session read back with capture-pane (tests/cli/monitor_tmux.py).
add_test(NAME cli.monitor_in_tmux
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/monitor_tmux.py ${BIN} ${CFG}
                 ${CMAKE_CURRENT_BINARY_DIR}/monitor_tmux)
set_tests_properties(cli.monitor_in_tmux PROPERTIES TIMEOUT 240)
# A peer nobody here wrote: socat speaks the protocol (one line each way, then close).
add_test(NAME cli.daemon_socat_speaks_the_protocol
         COMMAND ${EXPECT} 0 "^\\{\"ok\":true,\"pong\":true\\}$" -- ${CTLSRV} ${SOCKDIR}/socat.sock --
                 sh -c "printf 'PING\\r\\n' | socat -t 10 - UNIX-CONNECT:${SOCKDIR}/socat.sock")
# walkerctl telemetry (issue 11): a binary telemetry file converts to the very CSV the same run
# writes; a torn tail is ignored and said so (exit 0); a damaged block is named with what was
# recovered (exit 1); a file that is not telemetry this reader can read exits 2.
set(TL_RUN "${CTL} scenario ellipse --config ${CFG} --seconds 2 --seed 3 --telemetry")
add_test(NAME cli.telemetry_binary_converts_to_the_csv_of_the_same_run
         COMMAND sh -c "${TL_RUN} tl_same.csv >/dev/null && ${TL_RUN} tl_same.wtl >/dev/null && \
           ${CTL} telemetry tl_same.wtl -o tl_same_back.csv && cmp tl_same.csv tl_same_back.csv && \
           ${CTL} telemetry tl_same.wtl 2>/dev/null | cmp - tl_same.csv"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.telemetry_truncated_tail_is_ignored_and_reported
         COMMAND ${EXPECT} 0 "tl_cut.wtl: truncated: an unfinished last block ignored at byte" --
                 sh -c "${TL_RUN} tl_cut_full.wtl >/dev/null && \
                   head -c -1000 tl_cut_full.wtl > tl_cut.wtl && \
                   ${CTL} telemetry tl_cut.wtl -o tl_cut.csv"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# 2 s at 100 Hz and the controlled stop after them: blocks of 100 records; byte 5000 lies in the
# first. tl_good.csv is the same run undamaged.
set(TL_CORRUPT "${TL_RUN} tl_bad.wtl >/dev/null && ${CTL} telemetry tl_bad.wtl -o tl_good.csv \
    2>/dev/null && printf '\\377' | dd of=tl_bad.wtl bs=1 seek=5000 conv=notrunc 2>/dev/null && \
    ${CTL} telemetry tl_bad.wtl -o tl_bad.csv")
add_test(NAME cli.telemetry_corrupt_block_is_named_with_the_records_it_cost
         COMMAND ${EXPECT} 1 "tl_bad.wtl: corrupt: skipped at byte [0-9]+ \\([0-9]+ bytes\\): CRC mismatch; 100 records lost"
                 -- sh -c "${TL_CORRUPT}"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.telemetry_corrupt_file_still_yields_the_intact_records
         COMMAND ${EXPECT} 1 "tl_bad.wtl: [0-9]+ records \\([0-9]+ fields\\) in [0-9]+ intact blocks"
                 -- sh -c "${TL_CORRUPT} ; rc=$? ; \
                   test $(wc -l < tl_bad.csv) -eq $(($(wc -l < tl_good.csv) - 100)) || exit 9 ; exit $rc"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli.telemetry_corrupt_block_is_named_with_the_records_it_cost
                     cli.telemetry_corrupt_file_still_yields_the_intact_records
                     PROPERTIES RESOURCE_LOCK telemetry_tl_bad)
add_test(NAME cli.telemetry_future_version_exits_2
         COMMAND ${EXPECT} 2 "tl_future.wtl: format version 2 is newer than this reader understands \\(1\\)" --
                 sh -c "${TL_RUN} tl_future.wtl >/dev/null && \
                   printf '\\002' | dd of=tl_future.wtl bs=1 seek=8 conv=notrunc 2>/dev/null && \
                   ${CTL} telemetry tl_future.wtl"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.telemetry_not_a_telemetry_file_exits_2
         COMMAND ${EXPECT} 2 "walkerd.toml: not a walker telemetry file" -- ${CTL} telemetry ${CFG})
add_test(NAME cli.telemetry_empty_file_exits_2
         COMMAND ${EXPECT} 2 "tl_empty.wtl: empty file: not walker telemetry" --
                 sh -c ": > tl_empty.wtl && ${CTL} telemetry tl_empty.wtl"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.telemetry_missing_file_exits_2
         COMMAND ${EXPECT} 2 "/nonexistent.wtl: cannot open: No such file or directory" -- ${CTL}
                 telemetry /nonexistent.wtl)
# walkerctl config (issue 11): check as walkerd does at start, the generated default file, diff.
# The shipped file requires authenticated datagrams: valid with a key beside it (here: one made
# for the test), refused without, naming the key and the file it looked for (config/udp.key:
# a relative path is from the file's folder).
add_test(NAME cli.config_check_shipped_file_is_valid
         COMMAND sh -c "rm -f shipped_check.key && ${CTL} udp-key shipped_check.key >/dev/null && \
           ${EXPECT} 0 'walkerd.toml: valid$' -- ${CTL} config check ${CFG} \
           --set 'hal.udp.hmac_key_file=\"${CMAKE_CURRENT_BINARY_DIR}/shipped_check.key\"'"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.config_check_shipped_file_without_its_udp_key_names_it
         COMMAND ${EXPECT} 2 "hal.udp.hmac_key_file: ${PROJECT_SOURCE_DIR}/config/udp.key: cannot read HMAC key file" --
                 ${CTL} config check ${CFG})
add_test(NAME cli.config_check_names_the_key_exit_2
         COMMAND ${EXPECT} 2 "walkerd.toml: walkersim.faults.udp_loss_probability: must be >= 0 and <= 1, got 1.5" --
                 ${CTL} config check ${CFG} --set walkersim.faults.udp_loss_probability=1.5)
# One line per problem: two bad keys give two lines, each naming its key, and nothing else.
add_test(NAME cli.config_check_one_line_per_problem
         COMMAND sh -c "${CTL} config check ${CFG} --set robot.robot_mass_kg=-5.0 \
           --set supervisor.imu_timeout_s=0.0 >out_config_check.txt 2>&1; rc=$?; \
           cat out_config_check.txt; test $rc -eq 2 && test $(wc -l <out_config_check.txt) -eq 2 && \
           grep -q '^.*walkerd.toml: robot.robot_mass_kg: must be > 0, got -5' out_config_check.txt && \
           grep -q '^.*walkerd.toml: supervisor.imu_timeout_s: must be > 0 and <= 10, got 0' out_config_check.txt"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.config_check_unknown_key_exit_2
         COMMAND ${EXPECT} 2 "supervisor.imu_timeout: unknown key" -- ${CTL} config check ${CFG}
                 --set supervisor.imu_timeout=0.5)
add_test(NAME cli.config_check_missing_file_exit_2
         COMMAND ${EXPECT} 2 "/nonexistent.toml: cannot open" -- ${CTL} config check
                 /nonexistent.toml)
add_test(NAME cli.config_check_missing_fall_model_names_the_key
         COMMAND ${EXPECT} 2 "fall.model_file: .*nonexistent_model.bin" -- ${CTL} config check ${CFG}
                 --set "fall.model_file=\"nonexistent_model.bin\"")
add_test(NAME cli.config_check_missing_path_file_names_the_key
         COMMAND ${EXPECT} 2 "path.csv.file: /nonexistent.csv: cannot open path file" -- ${CTL}
                 config check ${CFG} --set "path.kind=\"csv\"" --set "path.csv.file=\"/nonexistent.csv\"")
add_test(NAME cli.config_defaults_is_the_shipped_file
         COMMAND sh -c "${CTL} config defaults | cmp - ${CFG}")
add_test(NAME cli.config_diff_says_what_needs_a_restart
         COMMAND sh -c "printf '[supervisor]\\nimu_timeout_s = 0.3\\n[hal.imu]\\nbaud = 115200\\n' \
           > diff_new.toml && ${EXPECT} 0 'hal.imu.baud: 921600 -> 115200 \\(needs a restart\\)' \
           -- ${CTL} config diff ${CFG} diff_new.toml && ${EXPECT} 0 \
           'supervisor.imu_timeout_s: 0.1 -> 0.3 \\(reloadable\\)' -- ${CTL} config diff ${CFG} diff_new.toml"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# The generated default file runs every scenario (--iterations is active training's length;
# the others run --seconds). Each in its own folder, beside a copy of the fall model it names.
foreach(scenario ellipse fall paper active active-paper)
  add_test(NAME cli.config_generated_file_runs_scenario_${scenario}
           COMMAND sh -c "mkdir -p generated_${scenario} && cd generated_${scenario} && \
             ${CTL} config defaults > walkerd.toml && \
             cp ${PROJECT_SOURCE_DIR}/config/fall_model.bin . && \
             rm -f udp.key && ${CTL} udp-key udp.key >/dev/null && \
             ${CTL} config check walkerd.toml && \
             ${CTL} scenario ${scenario} --config walkerd.toml --seconds 5 --iterations 1 >/dev/null"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# --- Issue 11: walkerd from the outside (tests/cli/walkerd_checks.py) ---------------------------
set(WALKERD_CHECKS ${CMAKE_CURRENT_SOURCE_DIR}/walkerd_checks.py)
# A program under a seccomp filter that refuses the named calls with EPERM, as walkerd.service's
# SystemCallFilter= does (issue 20).
add_executable(refuse_syscalls refuse_syscalls.cpp)
walker_target_defaults(refuse_syscalls)
# walkerd as its unit runs it, without systemd (tests/cli/walkerd_unit_checks.py): a refused
# system call is an exit 1 naming the call, never std::terminate; as user nobody with group
# dialout against walkersim's root:dialout 0660 ptys, reconnecting after SIGKILL and SIGTERM.
set(WALKERD_UNIT_CHECKS ${CMAKE_CURRENT_SOURCE_DIR}/walkerd_unit_checks.py)
foreach(check refused nonroot)
  add_test(NAME cli.walkerd_unit_${check}
           COMMAND /usr/bin/python3 ${WALKERD_UNIT_CHECKS} ${check} ${BIN} ${CFG}
                   ${CMAKE_CURRENT_BINARY_DIR}/walkerd_unit_${check})
  set_tests_properties(cli.walkerd_unit_${check} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                       REQUIRED_FILES $<TARGET_FILE:refuse_syscalls>)
endforeach()
# Issue 24: those tests and the other privilege-dropping ones (a child as uid 65534) once more
# with the checkout and the build tree under a root-only 0700 folder, as a clone under /root is
# (tests/cli/under_private_folder.sh: a private mount namespace, the same paths).
add_test(NAME cli.privilege_tests_pass_under_a_private_folder
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/under_private_folder.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR})
set_tests_properties(cli.privilege_tests_pass_under_a_private_folder PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME cli.walkersim_unknown_tty_group_exits_2_naming_the_key
         COMMAND ${EXPECT} 2 "walkersim.tty_group: group \"walker-no-such-group\": no such group"
                 -- $<TARGET_FILE:walkersim> --config ${CFG} --seconds 1
                 --set "walkersim.tty_group=\"walker-no-such-group\""
                 --set "hal.udp.authentication=\"none\"")
add_test(NAME cli.walkersim_non_string_tty_group_exits_2_naming_the_key
         COMMAND ${EXPECT} 2 "walkersim.tty_group" -- $<TARGET_FILE:walkersim> --config ${CFG}
                 --seconds 1 --set walkersim.tty_group=20)
foreach(check identical notify control second badinput threads keyfile unauthenticated)
  add_test(NAME cli.walkerd_${check}
           COMMAND /usr/bin/python3 ${WALKERD_CHECKS} ${check} ${BIN} ${CFG}
                   ${CMAKE_CURRENT_BINARY_DIR}/walkerd_${check})
endforeach()
set_tests_properties(cli.walkerd_identical PROPERTIES TIMEOUT 300)
# walkerd + walkersim as two processes over ptys, UDP and SLCAN: reaches TRACK, tracks, loses no IMU
# sample, reloads on SIGHUP. Overruns are reported, not judged (a shared machine stalls processes);
# `make hil` runs the 60 s version that also requires 0 overruns, on a quiet machine.
add_test(NAME cli.walkerd_against_walkersim_over_ptys_and_udp
         COMMAND /usr/bin/python3 ${WALKERD_CHECKS} walkersim ${BIN} ${CFG}
                 ${CMAKE_CURRENT_BINARY_DIR}/walkerd_walkersim 20)
set_tests_properties(cli.walkerd_against_walkersim_over_ptys_and_udp PROPERTIES TIMEOUT 240)
# The same two processes for walkerd's threads on devices, in the ThreadSanitizer build only
# (`make tsan`; elsewhere the test above runs them): the real-time thread, the housekeeping
# thread writing the telemetry file, the PSR re-estimation's, SIGHUP reloads from the main
# thread. Exit 0 and the reloads are judged, not the tracking: under a sanitizer on a busy
# machine the inputs may come late and the supervisor then stops safely, as it should.
set(WALKER_THREADED_DEVICE_TESTS "")
if(WALKER_TSAN)
  add_test(NAME cli.walkerd_on_walkersim_devices_threads
           COMMAND /usr/bin/python3 ${WALKERD_CHECKS} walkersim-threads ${BIN} ${CFG}
                   ${CMAKE_CURRENT_BINARY_DIR}/walkerd_walkersim_threads 20)
  set_tests_properties(cli.walkerd_on_walkersim_devices_threads PROPERTIES TIMEOUT 240)
  set(WALKER_THREADED_DEVICE_TESTS cli.walkerd_on_walkersim_devices_threads)
endif()

# walkersim's fault schedule refuses what it cannot do, naming the fault and what is wrong.
set(SIM $<TARGET_FILE:walkersim>)
add_test(NAME cli.walkersim_fault_unknown_kind_exits_2
         COMMAND ${EXPECT} 2 "unknown kind 'imu_melt' \\(known: imu_unplug, " --
                 ${SIM} --config ${CFG} --seconds 1 --fault imu_melt@1)
add_test(NAME cli.walkersim_fault_bad_probability_exits_2
         COMMAND ${EXPECT} 2 "imu_checksum@1=1.5': imu_checksum: the value must be a probability" --
                 ${SIM} --config ${CFG} --seconds 1 --fault imu_checksum@1=1.5)
add_test(NAME cli.walkersim_fault_stall_needs_a_duration_exits_2
         COMMAND ${EXPECT} 2 "imu_stall needs \\+D" -- ${SIM} --config ${CFG} --seconds 1
                 --fault imu_stall@1)

# Issue 13: the fault-injection matrix, one test per row (tools/fault_matrix.py; `make
# fault-matrix` runs them all and writes docs/fault_matrix.md). The rows come from the runner
# itself, so a new row is a new test. Bounds are in cycles from walkerd's telemetry; the
# runner's waits are hang guards only.
set(FAULT_MATRIX ${PROJECT_SOURCE_DIR}/tools/fault_matrix.py)
execute_process(COMMAND /usr/bin/python3 ${FAULT_MATRIX} --bin . --config . --list
                OUTPUT_VARIABLE FAULT_MATRIX_ROWS OUTPUT_STRIP_TRAILING_WHITESPACE
                COMMAND_ERROR_IS_FATAL ANY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${FAULT_MATRIX})
string(REPLACE "\n" ";" FAULT_MATRIX_ROWS "${FAULT_MATRIX_ROWS}")
foreach(row ${FAULT_MATRIX_ROWS})
  add_test(NAME cli.fault_matrix_${row}
           COMMAND /usr/bin/python3 ${FAULT_MATRIX} --bin ${BIN} --config ${CFG} --row ${row})
  set_tests_properties(cli.fault_matrix_${row} PROPERTIES TIMEOUT 180)
endforeach()

# Monte-Carlo fall scenarios (issue 12): the documented JSON, run by run; refusals.
add_test(NAME cli.scenario_incoordination_json_has_the_documented_fields
         COMMAND sh -c "${CTL} scenario incoordination --config ${CFG} --runs 2 --seed 100 \
           --baseline tracking --json > mc.json && /usr/bin/python3 -c \"import json; \
j = json.load(open('mc.json')); \
missing = [k for k in ('runs','falls','prevented','alarms','false_alarms','mean_lead_s', \
'velocity_rmse_after_alarm','max_relative_displacement_m','per_run') if k not in j]; \
per = [k for k in ('seed','event','event_s','alarm_s','fell','onset_s','impact_s', \
'max_relative_displacement_m','max_force_n') if k not in j['per_run'][0]]; \
assert not missing and not per, (missing, per); \
assert j['runs'] == 2 and [r['seed'] for r in j['per_run']] == [100, 101]; \
assert j['baseline']['falls'] >= 1 and j['falls'] == 0, j\"")
add_test(NAME cli.scenario_fall_controller_unknown_exits_2
         COMMAND ${EXPECT} 2 "unknown controller \"psr\" .known: psr-mpc, mpc, tracking." --
                 ${CTL} scenario normal --config ${CFG} --controller psr)
add_test(NAME cli.scenario_recorded_refuses_a_training_subject
         COMMAND ${EXPECT} 2 "SA01: the fall model was trained" -- ${CTL} scenario recorded
                 --config ${CFG} --subjects SA01 --data ${PROJECT_SOURCE_DIR}/tests/data)
add_test(NAME cli.scenario_recorded_names_a_missing_folder
         COMMAND ${EXPECT} 2 "/nonexistent" -- ${CTL} scenario recorded --config ${CFG}
                 --data /nonexistent)
add_test(NAME cli.plot_fall_writes_the_figures
         COMMAND sh -c "rm -rf plot_fall && ${CTL} scenario incoordination --config ${CFG} \
           --runs 1 --seed 6 --baseline tracking --seconds 30 --plot plot_fall >/dev/null && \
           test -s plot_fall/fig11_paths.png && test -s plot_fall/fig12_velocity.png && \
           test -s plot_fall/displacement.png")
# A recording that cannot be read is named, skipped and counted; the other runs go on.
add_test(NAME cli.scenario_recorded_skips_and_counts_an_unreadable_trial
         COMMAND sh -c "rm -rf rec_data && mkdir -p rec_data/SA03 && /usr/bin/python3 -c \"
import math
row = lambda a: '%d,%d,%d,%d,%d,%d,0,0,0;' % a
walk = [row((0, -256 + int(20 * math.sin(i / 10)), 0, 0, 0, 0)) for i in range(800)]
fall = [row((0, -256, 0, 0, 0, 0)) for i in range(300)] + [row((900, 900, 900, 0, 0, 0))] + \
       [row((0, 0, -256, 0, 0, 0)) for i in range(300)]
open('rec_data/SA03/D01_SA03_R01.txt', 'w').write(chr(10).join(walk))
open('rec_data/SA03/F01_SA03_R01.txt', 'w').write(chr(10).join(fall))
open('rec_data/SA03/F02_SA03_R01.txt', 'w').write('not,a,trial' + chr(10) + 'x;')\" && \
           ${CTL} scenario recorded --config ${CFG} --data rec_data --subjects SA03 --json \
             > rec.json 2> rec.err; grep -q 'F02_SA03_R01.txt' rec.err && /usr/bin/python3 -c \"
import json; j = json.load(open('rec.json'))
assert j['skipped'] == 1 and j['runs'] == 2, (j['skipped'], j['runs'])
assert j['recorded']['fall_trials'] == 1, j['recorded']\"")
# A run that cannot start (here: no fall model) stops the Monte-Carlo runs with the reason.
add_test(NAME cli.scenario_monte_carlo_without_a_fall_model_exits_2
         COMMAND ${EXPECT} 2 "/nonexistent.bin: cannot open fall-model file" -- ${CTL} scenario
                 normal --config ${CFG} --runs 4 --jobs 2 --set fall.model_file=\"/nonexistent.bin\")
# The Monte-Carlo workers change nothing but the time: three runs on two threads report, byte for
# byte, what one thread reports running them one after the other.
add_test(NAME cli.scenario_monte_carlo_on_two_threads_reports_what_one_thread_does
         COMMAND sh -c "${CTL} scenario normal --config ${CFG} --runs 3 --seed 7 --seconds 10 \
           --jobs 1 --json > mc_jobs1.json && ${CTL} scenario normal --config ${CFG} --runs 3 \
           --seed 7 --seconds 10 --jobs 2 --json > mc_jobs2.json && cmp mc_jobs1.json mc_jobs2.json"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# The CLI tests whose programs run several threads, for `make tsan` (`ctest -L threaded`, with
# the test executables labelled in tests/CMakeLists.txt): walkerd with all its threads busy, and
# ending on a start error with its log's thread running (a second walkerd), walkerd on devices
# (walkersim's): its real-time thread, the housekeeping thread writing the telemetry file, the
# PSR re-estimation's thread, SIGHUP reloads; the Monte-Carlo workers (finishing, and stopping
# each other on an error), the control socket's thread serving walkerctl.
set_tests_properties(cli.walkerd_threads cli.walkerd_second ${WALKER_THREADED_DEVICE_TESTS}
                     cli.scenario_monte_carlo_on_two_threads_reports_what_one_thread_does
                     cli.scenario_monte_carlo_without_a_fall_model_exits_2
                     cli.daemon_monitor_prints_plain_reports_when_not_a_terminal
                     cli.daemon_malformed_request_exits_2_and_is_counted_as_garbage
                     PROPERTIES LABELS threaded)

# --- Issue 13: the soak (make soak runs 24 simulated hours; docs/soak.md) -----------------------
# 10 simulated minutes of walkerd's loop with a fault every ~30 s: every one of the 13 kinds
# injected at least once and each detected as it must be (counters, SAFE_STOP cause), nothing
# else stopping the walker, forces within the limits, RSS flat after the first minute. Judged on
# the virtual clock only: a loaded machine changes the wall time, not the verdict.
add_test(NAME cli.soak_ten_simulated_minutes_every_fault_detected
         COMMAND sh -c "$<TARGET_FILE:walker-soak> --config ${CFG} --minutes 10 --fault-every 30 \
           --warmup 60 --report-every 60 --json soak10.json && /usr/bin/python3 -c \"
import json; j = json.load(open('soak10.json')); f = j['faults']
assert j['ok'] and j['cycles'] >= 60000, j['failures']
assert all(v['injected'] >= 1 and v['detected'] == v['injected'] for v in f.values()), f\"")
set_tests_properties(cli.soak_ten_simulated_minutes_every_fault_detected PROPERTIES TIMEOUT 180)
# The soak's checks can fail: an IMU timeout longer than the injected stall leaves the stall
# undetected; a storm threshold below the small bursts stops the walker where nothing should.
add_test(NAME cli.soak_fails_on_an_undetected_fault
         COMMAND ${EXPECT} 1 "FAILED: .*imu_stall at .* s: no IMU timeout" --
                 $<TARGET_FILE:walker-soak> --config ${CFG} --minutes 10 --fault-every 30
                 --warmup 60 --set supervisor.imu_timeout_s=1.0)
add_test(NAME cli.soak_fails_on_a_safe_stop_no_fault_explains
         COMMAND ${EXPECT} 1 "FAILED: .*SAFE_STOP \\(checksum error storm\\) .* after [a-z_]+_burst, which must cause none" --
                 $<TARGET_FILE:walker-soak> --config ${CFG} --minutes 10 --fault-every 30
                 --warmup 60 --set supervisor.crc_storm_errors=2)
set_tests_properties(cli.soak_fails_on_an_undetected_fault cli.soak_fails_on_a_safe_stop_no_fault_explains
                     PROPERTIES TIMEOUT 180)
add_test(NAME cli.soak_bad_option_exits_2
         COMMAND ${EXPECT} 2 "--minutes" -- $<TARGET_FILE:walker-soak> --config ${CFG} --minutes -3)

# --- Issue 20: Prometheus (docs/metrics.md) -----------------------------------------------------
# Debian's promtool on the reviewed rendering (tests/data/metrics/walkerd.prom, which test_metrics
# compares byte for byte) and on the alert rules; the rules' unit tests (every rule firing and
# not); walkerd --sim's textfile on its own and through node_exporter and prometheus on loopback
# ports (tools/prometheus_probe.py); a missing textfile folder. Skipped, saying why, without the
# Debian packages prometheus and prometheus-node-exporter.
set(PROMTOOL ${PROJECT_SOURCE_DIR}/tests/prometheus/promtool.sh)
add_test(NAME prometheus.metrics_sample_passes_promtool_check_metrics
         COMMAND ${PROMTOOL} check metrics ${PROJECT_SOURCE_DIR}/tests/data/metrics/walkerd.prom)
add_test(NAME prometheus.alert_rules_pass_promtool_check_rules
         COMMAND ${PROMTOOL} check rules ${PROJECT_SOURCE_DIR}/config/prometheus/walkerd.rules.yml)
add_test(NAME prometheus.alert_rules_unit_tests
         COMMAND ${PROMTOOL} test rules ${PROJECT_SOURCE_DIR}/tests/prometheus/walkerd_rules_test.yml)
set(METRICS_CHECKS ${CMAKE_CURRENT_SOURCE_DIR}/metrics_checks.py)
add_test(NAME cli.walkerd_metrics_reach_prometheus_and_pass_promtool
         COMMAND /usr/bin/python3 ${METRICS_CHECKS} metrics ${BIN} ${CFG}
                 ${CMAKE_CURRENT_BINARY_DIR}/walkerd_metrics)
add_test(NAME cli.walkerd_metrics_missing_folder_one_warning_counted_loop_unaffected
         COMMAND /usr/bin/python3 ${METRICS_CHECKS} badfolder ${BIN} ${CFG}
                 ${CMAKE_CURRENT_BINARY_DIR}/walkerd_metrics_badfolder)
set_tests_properties(prometheus.metrics_sample_passes_promtool_check_metrics
                     prometheus.alert_rules_pass_promtool_check_rules
                     prometheus.alert_rules_unit_tests
                     cli.walkerd_metrics_reach_prometheus_and_pass_promtool
                     PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(cli.walkerd_metrics_reach_prometheus_and_pass_promtool PROPERTIES TIMEOUT 180)
# For `make tsan`: walkerd's housekeeping thread writing (and failing to write) the textfile while
# the loop publishes its snapshots and the control socket's thread reads the counters.
set_tests_properties(cli.walkerd_metrics_missing_folder_one_warning_counted_loop_unaffected
                     PROPERTIES LABELS threaded)

# --- Issue 21: the tiers' thresholds in the configuration --------------------------------------
# Outside [0, 1]: refused naming the key. CAUTION's at or above FALL_GUARD's: exit 2 naming both,
# whether both are set or one is set against the model file's other.
add_test(NAME cli.fall_threshold_outside_0_1_exits_2_naming_the_key
         COMMAND ${EXPECT} 2 "fall.guard_threshold: must be >= 0 and <= 1, got 1.5" --
                 $<TARGET_FILE:walkerd> --config ${CFG} --sim --fast --duration 1
                 --set fall.guard_threshold=1.5)
add_test(NAME cli.fall_caution_threshold_above_the_guards_exits_2_naming_both
         COMMAND ${EXPECT} 2
                 "fall.caution_threshold \\(0.6\\) must be below fall.guard_threshold \\(0.5\\)" --
                 $<TARGET_FILE:walkerd> --config ${CFG} --sim --fast --duration 1
                 --set fall.guard_threshold=0.5 --set fall.caution_threshold=0.6)
add_test(NAME cli.fall_caution_threshold_above_the_models_guard_exits_2_naming_both
         COMMAND ${EXPECT} 2
                 "fall.caution_threshold \\(0.999\\) must be below fall.guard_threshold \\([0-9.]+, the model file's\\)" --
                 $<TARGET_FILE:walkerd> --config ${CFG} --sim --fast --duration 1
                 --set fall.caution_threshold=0.999)

# --- Issue 23: the trainer's MCAP reader and the recordings as fall-model trials -----------------
# tools/fall/mcap.py and tools/fall/recordings.py on files the script writes itself: values read
# back, a file cut off mid-chunk read up to its last complete chunk with the offset, a flipped
# byte and a bad opcode raised at their offsets; the mounting undone, 400 Hz → the 20 ms model
# steps, the impact found after a fall mark, a near-fall cut out, an unmarked recording negatives
# only (and saying so), the subject split. Under a second; skipped (77) without numpy.
add_test(NAME cli.fall_mcap_reader_and_recordings
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/fall/recordings_checks.py)
set_tests_properties(cli.fall_mcap_reader_and_recordings PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)

# --- Issue 23: MCAP recordings, checked by @mcap/core (tests/mcap, npm ci by install-deps) ---
set(MCAP_CHECKS ${CMAKE_CURRENT_SOURCE_DIR}/mcap_checks.py)
foreach(check recording sigkill corrupt marks)
  add_test(NAME cli.mcap_${check}
           COMMAND /usr/bin/python3 ${MCAP_CHECKS} $<TARGET_FILE_DIR:walkerd> ${CFG}
                   ${CMAKE_CURRENT_BINARY_DIR}/mcap_${check} ${check})
  set_tests_properties(cli.mcap_${check} PROPERTIES TIMEOUT 600)
endforeach()

# --- Issue 23: the session report (walkerctl report, docs/telemetry.md "The session report") ---
# The demo's run (the Makefile's demo target: incoordination, a FALL_GUARD entry) recorded as
# MCAP, reported, and the page rendered by Debian's Chromium (tests/mcap/render_page.mjs): every
# section there and visible, no request but the page itself, no failed image, no empty chart.
# Fails without chromium or tests/mcap's node modules (tools/install-deps.sh installs both). Then bad
# input: a recording without a session, a file that is not MCAP, a recording cut off mid-chunk
# (reported, with the note), a page that cannot be written.
set(REPORT_RUN "$<TARGET_FILE:walkerd> --config ${CFG} --sim --fast \
    --set supervisor.auto_arm=true --set 'supervisor.start_mode=\"track\"' \
    --set sim.incoordination.enabled=true --set sim.randomize_cog=true \
    --set sim.randomize_patient=true --set sim.seed=2")
set(RENDER_PAGE ${PROJECT_SOURCE_DIR}/tests/mcap/render_page.mjs)
add_test(NAME cli.report_of_the_demo_run_renders_in_chromium
         COMMAND sh -c "{ test -x /usr/bin/chromium && command -v node >/dev/null && \
             test -d ${PROJECT_SOURCE_DIR}/tests/mcap/node_modules/playwright-core; } || \
             { echo 'needs chromium and tests/mcap/node_modules: run tools/install-deps.sh'; exit 1; } && \
           rm -f report_demo.* && ${REPORT_RUN} --duration 60 --control-socket report_demo.sock \
             --telemetry report_demo.mcap >/dev/null 2>&1 && \
           ${CTL} report report_demo.mcap -o report_demo.html && \
           grep -q 'FALL_GUARD entered from TRACK' report_demo.html && \
           node ${RENDER_PAGE} report_demo.html report_demo.png --self-contained --width 1024 \
             --sections summary,path,speed,events,forces,learning && test -s report_demo.png"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli.report_of_the_demo_run_renders_in_chromium PROPERTIES TIMEOUT 180)
add_test(NAME cli.report_without_a_session_exits_1_saying_so
         COMMAND sh -c "rm -f report_idle.mcap && $<TARGET_FILE:walkerd> --config ${CFG} --sim \
             --fast --duration 2 --control-socket report_idle.sock --telemetry report_idle.mcap \
             >/dev/null 2>&1 && ${EXPECT} 1 \
             '^report_idle.mcap: no session in this recording: none of its [0-9]+ cycles is in TRACK, FALL_GUARD or ACTIVE' \
             -- ${CTL} report report_idle.mcap -o report_idle.html && test ! -e report_idle.html"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.report_not_an_mcap_file_exits_2
         COMMAND ${EXPECT} 2 "walkerd.toml: not an MCAP recording" -- ${CTL} report ${CFG}
                 -o ${CMAKE_CURRENT_BINARY_DIR}/report_not_mcap.html)
add_test(NAME cli.report_of_a_cut_off_recording_has_a_note
         COMMAND sh -c "rm -f report_cut.* && ${REPORT_RUN} --duration 20 \
             --control-socket report_cut.sock --telemetry report_cut_whole.mcap >/dev/null 2>&1 && \
           head -c $(( $(stat -c %s report_cut_whole.mcap) * 2 / 3 )) report_cut_whole.mcap \
             > report_cut.mcap && \
           ${EXPECT} 0 'report_cut.mcap: This recording is cut off .* read up to byte [0-9]+' \
             -- ${CTL} report report_cut.mcap -o report_cut.html && \
           grep -q '<p class=\"note\">This recording is cut off' report_cut.html"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.report_that_cannot_be_written_exits_1
         COMMAND sh -c "rm -f report_nowrite.mcap && ${REPORT_RUN} --duration 5 \
             --control-socket report_nowrite.sock --telemetry report_nowrite.mcap \
             >/dev/null 2>&1 && ${EXPECT} 1 '/nonexistent/report.html.tmp: create' \
             -- ${CTL} report report_nowrite.mcap -o /nonexistent/report.html"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
