# promtool test rules for config/prometheus/walkerd.rules.yml (ctest: prometheus.rules_unit_tests):
# every rule with input series that make it fire and series that must not, the alerts' labels
# and rendered annotations compared in full. The series are those of one walker's node_exporter
# target (instance, job), as Prometheus stores them after a scrape.
rule_files:
  - ../../config/prometheus/walkerd.rules.yml

evaluation_interval: 15s

tests:
  # SAFE_STOP: from the first evaluation that sees it until the fault is reset; any other mode
  # never alerts.
  - interval: 1m
    input_series:
      - series: 'walkerd_mode{mode="safe_stop", instance="walker-3:9100", job="walkers"}'
        values: '0 0 1 1 0'
      - series: 'walkerd_mode{mode="idle", instance="walker-3:9100", job="walkers"}'
        values: '1 1 0 0 1'
    alert_rule_test:
      - eval_time: 1m
        alertname: WalkerdSafeStop
        exp_alerts: []
      - eval_time: 2m
        alertname: WalkerdSafeStop
        exp_alerts:
          - exp_labels:
              severity: critical
              mode: safe_stop
              instance: walker-3:9100
              job: walkers
            exp_annotations:
              summary: "Walker walker-3:9100 is in SAFE_STOP"
              description: "walkerd stopped the walker on a fault and holds it until an operator runs `walkerctl reset-fault` (walkerd_fault_latched names the fault; walkerctl status and the journal say more)."
      - eval_time: 4m
        alertname: WalkerdSafeStop
        exp_alerts: []

  # Overruns: 3 at 20 min fire; walker-2's walkerd restarted (its counter back to 0, then
  # steady), which is a counter reset and no overrun.
  - interval: 1m
    input_series:
      - series: 'walkerd_loop_overruns_total{instance="walker-1:9100", job="walkers"}'
        values: '0x20 3x30'
      - series: 'walkerd_loop_overruns_total{instance="walker-2:9100", job="walkers"}'
        values: '7x10 0x40'
    alert_rule_test:
      - eval_time: 19m
        alertname: WalkerdLoopOverruns
        exp_alerts: []
      - eval_time: 25m
        alertname: WalkerdLoopOverruns
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: walker-1:9100
              job: walkers
            exp_annotations:
              summary: "Walker walker-1:9100: control loop overran its deadline"
              description: "3 control cycles ended after their deadline in the last 10 minutes (walkerd_loop_overruns_total; the lateness and compute time are walkerd_loop_lateness_seconds and walkerd_loop_compute_seconds)."
      # Ten minutes without a new overrun: resolved.
      - eval_time: 40m
        alertname: WalkerdLoopOverruns
        exp_alerts: []

  # A stale input while armed, for 30 s. The IMU goes stale at 1 min while disarmed (no alert),
  # the walker is armed at 2 min (pending, then firing from 2 min 30 s); the drives never
  # answered (+Inf) on walker-2, which is disarmed; the pose is fresh.
  - interval: 10s
    input_series:
      - series: 'walkerd_armed{instance="walker-1:9100", job="walkers"}'
        values: '0x11 1x30'
      - series: 'walkerd_input_age_seconds{input="imu", instance="walker-1:9100", job="walkers"}'
        values: '0.0025x5 3.5x36'
      - series: 'walkerd_input_timeout_seconds{input="imu", instance="walker-1:9100", job="walkers"}'
        values: '0.1x41'
      - series: 'walkerd_input_age_seconds{input="robot_pose", instance="walker-1:9100", job="walkers"}'
        values: '0.004x41'
      - series: 'walkerd_input_timeout_seconds{input="robot_pose", instance="walker-1:9100", job="walkers"}'
        values: '0.1x41'
      - series: 'walkerd_armed{instance="walker-2:9100", job="walkers"}'
        values: '0x41'
      - series: 'walkerd_input_age_seconds{input="drives", instance="walker-2:9100", job="walkers"}'
        values: '+Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf'
      - series: 'walkerd_input_timeout_seconds{input="drives", instance="walker-2:9100", job="walkers"}'
        values: '0.1x41'
    alert_rule_test:
      - eval_time: 1m50s
        alertname: WalkerdInputStaleWhileArmed
        exp_alerts: []
      - eval_time: 2m10s
        alertname: WalkerdInputStaleWhileArmed
        exp_alerts: []
      - eval_time: 2m40s
        alertname: WalkerdInputStaleWhileArmed
        exp_alerts:
          - exp_labels:
              severity: warning
              input: imu
              instance: walker-1:9100
              job: walkers
            exp_annotations:
              summary: "Walker walker-1:9100: input imu is stale while armed"
              description: "The walker is armed but its imu input is 3.5 s old (+Inf: none received since walkerd started), older than its timeout (walkerd_input_timeout_seconds): it cannot start a session. Check the sensor, its cable or its network link (docs/protocols.md)."

  # An input never received (+Inf) on an armed walker alerts too.
  - interval: 10s
    input_series:
      - series: 'walkerd_armed{instance="walker-2:9100", job="walkers"}'
        values: '1x10'
      - series: 'walkerd_input_age_seconds{input="drives", instance="walker-2:9100", job="walkers"}'
        values: '+Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf +Inf'
      - series: 'walkerd_input_timeout_seconds{input="drives", instance="walker-2:9100", job="walkers"}'
        values: '0.1x10'
    alert_rule_test:
      - eval_time: 1m
        alertname: WalkerdInputStaleWhileArmed
        exp_alerts:
          - exp_labels:
              severity: warning
              input: drives
              instance: walker-2:9100
              job: walkers
            exp_annotations:
              summary: "Walker walker-2:9100: input drives is stale while armed"
              description: "The walker is armed but its drives input is +Inf s old (+Inf: none received since walkerd started), older than its timeout (walkerd_input_timeout_seconds): it cannot start a session. Check the sensor, its cable or its network link (docs/protocols.md)."

  # Datagrams rejected: bad_hmac climbing by 60 a minute fires, a couple of reordered ones over
  # the same time do not.
  - interval: 1m
    input_series:
      - series: 'walkerd_udp_datagrams_rejected_total{reason="bad_hmac", instance="walker-1:9100", job="walkers"}'
        values: '0x5 0+60x10'
      - series: 'walkerd_udp_datagrams_rejected_total{reason="out_of_order", instance="walker-1:9100", job="walkers"}'
        values: '0x5 1 1 2 2 2 2 2 2 2 2'
    alert_rule_test:
      - eval_time: 5m
        alertname: WalkerdUdpRejectionsRising
        exp_alerts: []
      - eval_time: 12m
        alertname: WalkerdUdpRejectionsRising
        exp_alerts:
          - exp_labels:
              severity: warning
              reason: bad_hmac
              instance: walker-1:9100
              job: walkers
            exp_annotations:
              summary: "Walker walker-1:9100: speed/pose datagrams rejected (bad_hmac)"
              description: "300 datagrams were rejected as bad_hmac in the last 5 minutes (walkerd_udp_datagrams_rejected_total). A sensor with the wrong key or clock, a damaged link, or someone sending to the walker's port."

  # Telemetry records lost to a failing file fire; a queue that never overflowed does not.
  - interval: 1m
    input_series:
      - series: 'walkerd_telemetry_records_lost_total{reason="write_failed", instance="walker-1:9100", job="walkers"}'
        values: '0x5 0+100x5'
      - series: 'walkerd_telemetry_records_lost_total{reason="queue_full", instance="walker-1:9100", job="walkers"}'
        values: '0x10'
    alert_rule_test:
      - eval_time: 5m
        alertname: WalkerdTelemetryRecordsLost
        exp_alerts: []
      - eval_time: 8m
        alertname: WalkerdTelemetryRecordsLost
        exp_alerts:
          - exp_labels:
              severity: warning
              reason: write_failed
              instance: walker-1:9100
              job: walkers
            exp_annotations:
              summary: "Walker walker-1:9100: telemetry records lost (write_failed)"
              description: "200 telemetry records were lost in the last 10 minutes (reason write_failed: write_failed is the file or the disk, queue_full a writer that fell behind the loop)."

  # The metrics file: walker-1's walkerd last wrote at 3 min and its last file says running
  # (older than 60 s from the evaluation after 4 min, firing 1 min later); walker-2's exited
  # cleanly at 3 min (walkerd_running 0: no alert); another old textfile is not walkerd's.
  - interval: 1m
    input_series:
      - series: 'node_textfile_mtime_seconds{file="/var/lib/prometheus/node-exporter/walkerd.prom", instance="walker-1:9100", job="walkers"}'
        values: '0 60 120 180x10'
      - series: 'walkerd_running{instance="walker-1:9100", job="walkers"}'
        values: '1x13'
      - series: 'node_textfile_mtime_seconds{file="/var/lib/prometheus/node-exporter/walkerd.prom", instance="walker-2:9100", job="walkers"}'
        values: '0 60 120 180x10'
      - series: 'walkerd_running{instance="walker-2:9100", job="walkers"}'
        values: '1 1 1 0x10'
      - series: 'node_textfile_mtime_seconds{file="/var/lib/prometheus/node-exporter/apt.prom", instance="walker-2:9100", job="walkers"}'
        values: '0x13'
    alert_rule_test:
      - eval_time: 4m
        alertname: WalkerdMetricsStale
        exp_alerts: []
      - eval_time: 5m
        alertname: WalkerdMetricsStale
        exp_alerts: []
      - eval_time: 6m30s
        alertname: WalkerdMetricsStale
        exp_alerts:
          - exp_labels:
              severity: warning
              file: /var/lib/prometheus/node-exporter/walkerd.prom
              instance: walker-1:9100
              job: walkers
            exp_annotations:
              summary: "Walker walker-1:9100: walkerd's metrics are stale"
              description: "walkerd.prom was last written 3m 30s ago without walkerd exiting cleanly: walkerd has crashed, hung or failed (systemctl status walkerd on the walker). The walkerd_* figures shown are its last."
