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
