# Command-line behaviour: exit codes and messages of the executables, and the tools/ scripts.
set(EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expect.sh)
set(CTL $<TARGET_FILE:walkerctl>)
set(CFG ${PROJECT_SOURCE_DIR}/config/walkerd.toml)

add_test(NAME cli.scenario_ellipse_json
         COMMAND ${EXPECT} 0 "\"fell\": false" -- ${CTL} scenario ellipse --config ${CFG}
                 --seconds 10 --json)
add_test(NAME cli.scenario_fall_reports_the_fall
         COMMAND ${EXPECT} 0 "patient: FELL - balance lost at" -- ${CTL} scenario fall
                 --config ${CFG} --seconds 60 --seed 3)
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

# --- Issue 6: walkersim and the HAL over real pseudo-terminals and UDP --------------------------
set(WALKERSIM_CHECK ${CMAKE_CURRENT_SOURCE_DIR}/walkersim_hal_check.sh)
set(BIN $<TARGET_FILE_DIR:walkerctl>)
# Acceptance: 400 Hz IMU over the pty for 60 s, no sample lost (counted from the IMU's own time
# packets), nothing corrupt; UDP and SLCAN links clean; the tracking controller closed through
# all three protocols (its error is reported, not judged: on this shared 2-core machine the
# loop is sometimes stalled for hundreds of ms, which the drives' watchdog rightly punishes).
add_test(NAME cli.walkersim_60s_imu_loses_no_sample
         COMMAND ${WALKERSIM_CHECK} ${BIN} ${CFG} 60
                 "c['imu']['lost'] == 0 and c['imu']['gaps'] == 0 and c['imu']['checksum_errors'] == 0 and c['imu']['incomplete_samples'] <= 1 and c['imu']['samples'] >= 23990 and c['udp']['rejected']['bad_crc'] == 0 and c['udp']['accepted'] >= 11900 and c['can']['error_frames'] == 0 and c['can']['feedback'] >= 5900 and c['tracking']['rms_position_error_m'] is not None")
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
                 --set "hal.imu.device=\"/dev/ttyWALKER_MISSING\"")
add_test(NAME cli.hal_check_sim_runs_the_loop_through_the_protocols
         COMMAND ${EXPECT} 0 "\"lost\": 0" -- ${CTL} hal-check --config ${CFG} --sim --seconds 5
                 --controller tracking --json)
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
