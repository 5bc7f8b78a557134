# Prometheus alerting rules for a paxsense fleet server, on the metrics its GET /metrics serves
# (README: "GET /metrics"). Installed with the server package as
# /usr/share/paxsense/prometheus/paxsense-alerts.yml; add it to prometheus.yml's rule_files and
# scrape the server with job="paxsense" (scheme https; /metrics needs no key: it holds counts,
# never names or credentials). Thresholds are starting points; tune them to the fleet. Checked
# by `promtool check rules` and the unit tests in
# tests/packaging/paxsense-alerts.test.yml (scripts/test-alert-rules.sh).
groups:
  - name: paxsense-server
    rules:
      - alert: PaxsenseServerDown
        expr: up{job="paxsense"} == 0
        for: 2m
        labels: {severity: critical}
        annotations:
          summary: "paxsense-server {{ $labels.instance }} does not answer /metrics"
          description: "No uploads are stored and no displays are fed while it is down; agents keep their summaries in their spools."

      - alert: PaxsenseStorageFull
        expr: increase(paxsense_storage_full_total[10m]) > 0
        labels: {severity: critical}
        annotations:
          summary: "paxsense-server refuses uploads: the database cannot grow"
          description: "Uploads get 503 storage_full (a full disk, or --max-db-mb reached); agents hold them in their spools until room is made. Free disk space, raise --max-db-mb or lower --retention-days or --interim-estimate-days."

      - alert: PaxsenseDatabaseNearCap
        expr: paxsense_database_bytes / paxsense_database_max_bytes > 0.9
        for: 15m
        labels: {severity: warning}
        annotations:
          summary: "paxsense's database is at {{ $value | humanizePercentage }} of its --max-db-mb cap"

      - alert: PaxsenseServerErrors
        expr: sum by (instance) (rate(paxsense_http_requests_total{status=~"5.."}[5m])) > 0.1
        for: 10m
        labels: {severity: warning}
        annotations:
          summary: "paxsense-server {{ $labels.instance }} answers {{ printf \"%.2f\" $value }} requests/s with a 5xx"
          description: "The server's log has a line per request with its status (and who made it)."

      - alert: PaxsenseUploadThreadsBusy
        expr: |
          sum by (instance) (rate(paxsense_http_request_duration_seconds_sum{route="/api/v1/summaries"}[5m]))
            / max by (instance) (paxsense_http_threads) > 0.8
        for: 15m
        labels: {severity: warning}
        annotations:
          summary: "uploads hold {{ $value | humanizePercentage }} of paxsense-server {{ $labels.instance }}'s I/O threads"
          description: "An upload holds an I/O thread until its commit, so --threads bounds the uploads in flight; when they are all held, agents wait for a thread and the commits share fewer uploads. Raise --threads towards the number of agents uploading at once (docs/performance.md, 'Uploads in flight')."

      - alert: PaxsenseEstimatesFailing
        expr: |
          sum by (instance) (rate(paxsense_estimates_total{outcome="failed"}[15m]))
            / sum by (instance) (rate(paxsense_estimates_total[15m])) > 0.1
        for: 15m
        labels: {severity: warning}
        annotations:
          summary: "{{ $value | humanizePercentage }} of uploads get no passenger estimate"
          description: "The server logs 'no estimate for car … seq …' with the reason (a summary the model cannot use: a wrong car class or calibration, or a sensor mounted other than configured)."

      - alert: PaxsenseEstimatesFitPoorly
        expr: |
          sum by (instance) (rate(paxsense_estimates_poor_fit_total[1h]))
            / sum by (instance) (rate(paxsense_estimates_total{outcome="ok"}[1h])) > 0.01
        for: 30m
        labels: {severity: warning}
        annotations:
          summary: "{{ $value | humanizePercentage }} of passenger estimates fit the model poorly"
          description: "Their spectra are not what the car's model gives (poor_fit in the API): a sensor mounted other than its agent says, a noisy sensor, or a wrong car class or calibration, and those estimates are not to be trusted. The server logs 'car … seq …: its spectrum fits the model poorly' once an hour per car."

      - alert: PaxsenseEstimatorTablesRebuilt
        expr: increase(paxsense_estimator_table_builds_total[1h]) > 6
        labels: {severity: warning}
        annotations:
          summary: "paxsense-server keeps rebuilding estimator tables"
          description: "The fleet's car classes and sensor positions need more tables than --estimator-cache-mb holds; each rebuild delays uploads by 1-3 s. Raise --estimator-cache-mb."

      - alert: PaxsenseWalCheckpointsFailing
        expr: increase(paxsense_wal_checkpoint_failures_total[30m]) > 0
        for: 30m
        labels: {severity: warning}
        annotations:
          summary: "paxsense's database write-ahead log is not being checkpointed"
          description: "The WAL file grows until a checkpoint succeeds; a long-running reader (a backup, a sqlite3 shell) can hold it."

      - alert: PaxsenseOpenFilesNearLimit
        expr: process_open_fds{job="paxsense"} / process_max_fds{job="paxsense"} > 0.8
        for: 5m
        labels: {severity: warning}
        annotations:
          summary: "paxsense-server uses {{ $value | humanizePercentage }} of its open-file limit"
          description: "Every agent and display connection takes one; raise LimitNOFILE in the unit."

  - name: paxsense-credentials
    rules:
      - alert: PaxsenseCertificateExpiring
        expr: paxsense_tls_certificate_expiry_timestamp_seconds - time() < 14 * 86400
        labels: {severity: warning}
        annotations:
          summary: "paxsense-server's TLS certificate ends in {{ $value | humanizeDuration }}"
          description: "Renew it and send the server SIGHUP (systemctl reload paxsense-server); agents that pin the key need a renewal with the same key, or the new pin first."

      - alert: PaxsenseCertificateReloadFailed
        expr: increase(paxsense_tls_reload_failures_total[1h]) > 0
        labels: {severity: warning}
        annotations:
          summary: "a TLS certificate reload was refused; the old certificate is still served"
          description: "The server's log says why (a malformed file, or a key that is not the certificate's)."

      - alert: PaxsenseDeviceTokensExpiring
        expr: paxsense_device_tokens_expiring > 0
        labels: {severity: warning}
        annotations:
          summary: "device tokens that expire within two weeks: {{ $value }}"
          description: "A car whose token has expired uploads nothing. Replace them (POST /api/v1/devices/{id}/token: the device keeps its id and its spooled summaries); the dashboard names the cars."

      - alert: PaxsenseDeviceTokensExpired
        expr: paxsense_device_tokens_expired > 0
        labels: {severity: critical}
        annotations:
          summary: "device tokens that have expired (their cars upload nothing): {{ $value }}"

      - alert: PaxsenseApiKeysExpiring
        expr: paxsense_api_keys_expiring > 0
        labels: {severity: warning}
        annotations:
          summary: "API keys that expire within two weeks: {{ $value }} (GET /api/v1/keys names them)"

  - name: paxsense-fleet
    rules:
      - alert: PaxsenseDevicesSilent
        # A train that is switched off at night silences its agents too; where the fleet sleeps,
        # add a time-of-day condition (for example `and on() hour() >= 4`).
        expr: paxsense_devices_silent > 0
        for: 15m
        labels: {severity: warning}
        annotations:
          summary: "silent cars (no upload and no heartbeat within --device-silent-after): {{ $value }}"
          description: "No upload and no heartbeat: the agent, its power or its network is down. The dashboard marks the cars as silent; GET /api/v1/devices lists them."

      - alert: PaxsenseSensorFault
        expr: paxsense_devices_sensor_fault > 0
        for: 10m
        labels: {severity: warning}
        annotations:
          summary: "cars whose sensor is not working: {{ $value }}"
          description: "Their agents are up but make no summaries; the dashboard shows each one's sensor status (for example 'failed: i2c …' or 'no samples for 120 s')."

      - alert: PaxsenseSpoolsDropping
        expr: delta(paxsense_devices_dropped_summaries[1h]) > 0
        labels: {severity: warning}
        annotations:
          summary: "summaries dropped by cars' full spools in the last hour: about {{ printf \"%.0f\" $value }}"
          description: "A spool that is full drops new summaries: the car has been unable to upload for long (spool_max_records / spool_max_mb)."

      - alert: PaxsenseDeviceClocksOff
        expr: paxsense_devices_clock_off > 0 or paxsense_devices_clock_unsynchronized > 0
        for: 30m
        labels: {severity: warning}
        annotations:
          summary: "cars' clocks are off or not synchronised"
          description: "Their rides carry wrong times; check NTP on the cars the dashboard names."

      - alert: PaxsenseFeedClientsFallingBehind
        expr: increase(paxsense_feed_slow_disconnects_total[15m]) > 20
        labels: {severity: info}
        annotations:
          summary: "feed clients disconnected for staying behind in 15 min: about {{ printf \"%.0f\" $value }}"
          description: "Displays on slow links; they reconnect by themselves."
