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
                   "^\\{\"trials\":48,\"falls\":0,\"adls\":48,\"tp\":0,\"fp\":[0-9]+,\"fn\":0,\"tn\":[0-9]+,\"precision\":[0-9.e-]+,\"sensitivity\":0\\.0,\"specificity\":[0-9.e-]+,\"f1\":[0-9.e-]+,\"lead_time_s\":\\{\"mean\":[0-9.e-]+,\"median\":[0-9.e-]+,\"min\":[0-9.e-]+\\},\"per_trial\":\\[\\{\"file\":\"D01_SE02_R01.txt\",\"alarm_onsets_s\":\\["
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
