# Alerting rules for a clinic's walkers (docs/metrics.md, "Alerts"). Installed by the walkerd
# package as /usr/share/walkerd/prometheus/walkerd.rules.yml; copy it to the Prometheus server
# that scrapes the walkers' node_exporters and name it under rule_files in prometheus.yml.
# Checked by `promtool check rules`, unit-tested by `promtool test rules` with
# tests/prometheus/walkerd_rules_test.yml (every rule, firing and not firing).
#
# Every series is one walker's (its node_exporter target: labels instance and job, and whatever
# labels the clinic's scrape configuration adds); the rules keep those labels, so an alert names
# the walker.
groups:
  - name: walkerd
    rules:
      # SAFE_STOP is latched until an operator resets the fault (walkerctl reset-fault): the
      # walker stopped itself on a fault and waits for a person. At once, no `for`.
      - alert: WalkerdSafeStop
        expr: walkerd_mode{mode="safe_stop"} == 1
        labels:
          severity: critical
        annotations:
          summary: "Walker {{ $labels.instance }} is in SAFE_STOP"
          description: >-
            walkerd stopped the walker on a fault and holds it until an operator runs
            `walkerctl reset-fault` (walkerd_fault_latched names the fault; walkerctl status
            and the journal say more).

      # A cycle that ends after its deadline; five in a row stop the walker (SAFE_STOP,
      # loop.overrun_streak). Any overrun on a real walker is worth a look: another process
      # competing for the CPU, thermal throttling, a failing disk stalling the kernel.
      - alert: WalkerdLoopOverruns
        expr: increase(walkerd_loop_overruns_total[10m]) > 0
        labels:
          severity: warning
        annotations:
          summary: "Walker {{ $labels.instance }}: control loop overran its deadline"
          description: >-
            {{ $value | printf "%.0f" }} control cycles ended after their deadline in the last
            10 minutes (walkerd_loop_overruns_total; the lateness and compute time are
            walkerd_loop_lateness_seconds and walkerd_loop_compute_seconds).

      # Armed, an input older than its timeout: the operator's `walkerctl mode track` will be
      # refused (a moving walker would already be in SAFE_STOP, which the rule above reports).
      # An input never received has the age +Inf. 30 s: more than a few of walkerd's writes (every
      # 5 s), so a sample that was late at the moment of one write does not alert.
      - alert: WalkerdInputStaleWhileArmed
        expr: >-
          (walkerd_input_age_seconds > walkerd_input_timeout_seconds)
          and ignoring (input) (walkerd_armed == 1)
        for: 30s
        labels:
          severity: warning
        annotations:
          summary: "Walker {{ $labels.instance }}: input {{ $labels.input }} is stale while armed"
          description: >-
            The walker is armed but its {{ $labels.input }} input is {{ $value }} s old (+Inf:
            none received since walkerd started), older than its timeout
            (walkerd_input_timeout_seconds): it cannot start a session. Check the sensor, its
            cable or its network link (docs/protocols.md).

      # Datagrams refused, by reason: bad_hmac / missing_hmac (a sender with another key, or
      # someone trying), replayed (a capture sent again), out_of_order, bad_crc (a damaged
      # link), not_allowed (a sender outside hal.udp.allow). A few are noise; more are not.
      - alert: WalkerdUdpRejectionsRising
        expr: increase(walkerd_udp_datagrams_rejected_total[5m]) > 5
        labels:
          severity: warning
        annotations:
          summary: "Walker {{ $labels.instance }}: speed/pose datagrams rejected ({{ $labels.reason }})"
          description: >-
            {{ $value | printf "%.0f" }} datagrams were rejected as {{ $labels.reason }} in the
            last 5 minutes (walkerd_udp_datagrams_rejected_total). A sensor with the wrong key or
            clock, a damaged link, or someone sending to the walker's port.

      # The telemetry file is the session's record: a full disk or a failing card loses it.
      - alert: WalkerdTelemetryRecordsLost
        expr: increase(walkerd_telemetry_records_lost_total[10m]) > 0
        labels:
          severity: warning
        annotations:
          summary: "Walker {{ $labels.instance }}: telemetry records lost ({{ $labels.reason }})"
          description: >-
            {{ $value | printf "%.0f" }} telemetry records were lost in the last 10 minutes
            (reason {{ $labels.reason }}: write_failed is the file or the disk, queue_full a
            writer that fell behind the loop).

      # walkerd rewrites its file every few seconds while it runs and writes walkerd_running 0
      # into the last one as it exits cleanly. A file that stopped changing while it still says
      # running is a walkerd that crashed, hung or was killed (systemd restarts it within
      # seconds; one that stays stale has failed for good).
      - alert: WalkerdMetricsStale
        expr: >-
          (time() - node_textfile_mtime_seconds{file=~"(.*/)?walkerd\\.prom"} > 60)
          and ignoring (file) (walkerd_running == 1)
        for: 1m
        labels:
          severity: warning
        annotations:
          summary: "Walker {{ $labels.instance }}: walkerd's metrics are stale"
          description: >-
            walkerd.prom was last written {{ $value | humanizeDuration }} ago without walkerd
            exiting cleanly: walkerd has crashed, hung or failed (systemctl status walkerd on
            the walker). The walkerd_* figures shown are its last.
