# Unit tests of packaging/prometheus/paxsense-alerts.yml (promtool test rules): for each alert,
# series that must fire it and series that must not. Run by scripts/test-alert-rules.sh.
rule_files:
  - ../../packaging/prometheus/paxsense-alerts.yml
evaluation_interval: 1m

tests:
  # A server that stops answering; a healthy one beside it.
  - interval: 1m
    input_series:
      - series: 'up{job="paxsense", instance="a"}'
        values: '1 1 0 0 0 0'
      - series: 'up{job="paxsense", instance="b"}'
        values: '1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 3m
        alertname: PaxsenseServerDown
        exp_alerts: []
      - eval_time: 5m
        alertname: PaxsenseServerDown
        exp_alerts:
          - exp_labels: {severity: critical, job: paxsense, instance: a}
            exp_annotations:
              summary: "paxsense-server a does not answer /metrics"
              description: "No uploads are stored and no displays are fed while it is down; agents keep their summaries in their spools."

  # Storage: refusals, and a database near its cap.
  - interval: 1m
    input_series:
      - series: 'paxsense_storage_full_total{instance="a"}'
        values: '0 0 0 3 5 5 5 5 5 5 5 5 5 5 5 5 5 5'
      - series: 'paxsense_database_bytes{instance="a"}'
        values: '800+10x15 950x15'
      - series: 'paxsense_database_max_bytes{instance="a"}'
        values: '1000x30'
    alert_rule_test:
      - eval_time: 2m
        alertname: PaxsenseStorageFull
        exp_alerts: []
      - eval_time: 5m
        alertname: PaxsenseStorageFull
        exp_alerts:
          - exp_labels: {severity: critical, instance: a}
            exp_annotations:
              summary: "paxsense-server refuses uploads: the database cannot grow"
              description: "Uploads get 503 storage_full (a full disk, or --max-db-mb reached); agents hold them in their spools until room is made. Free disk space, raise --max-db-mb or lower --retention-days or --interim-estimate-days."
      - eval_time: 17m
        alertname: PaxsenseStorageFull
        exp_alerts: []
      # Above 90 % from minute 11 (910 bytes); for 15 minutes by minute 26.
      - eval_time: 20m
        alertname: PaxsenseDatabaseNearCap
        exp_alerts: []
      - eval_time: 27m
        alertname: PaxsenseDatabaseNearCap
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "paxsense's database is at 95% of its --max-db-mb cap"

  # 5xx answers: 0.2/s on one server, none on another.
  - interval: 1m
    input_series:
      - series: 'paxsense_http_requests_total{instance="a", route="/api/v1/summaries", method="POST", status="500"}'
        values: '0+12x30'
      - series: 'paxsense_http_requests_total{instance="b", route="/api/v1/summaries", method="POST", status="200"}'
        values: '0+600x30'
    alert_rule_test:
      - eval_time: 20m
        alertname: PaxsenseServerErrors
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "paxsense-server a answers 0.20 requests/s with a 5xx"
              description: "The server's log has a line per request with its status (and who made it)."

  # Estimates: a fifth failing on one server, one in a thousand on another.
  - interval: 1m
    input_series:
      - series: 'paxsense_estimates_total{instance="a", outcome="ok"}'
        values: '0+80x40'
      - series: 'paxsense_estimates_total{instance="a", outcome="failed"}'
        values: '0+20x40'
      - series: 'paxsense_estimates_total{instance="b", outcome="ok"}'
        values: '0+999x40'
      - series: 'paxsense_estimates_total{instance="b", outcome="failed"}'
        values: '0+1x40'
    alert_rule_test:
      - eval_time: 35m
        alertname: PaxsenseEstimatesFailing
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "20% of uploads get no passenger estimate"
              description: "The server logs 'no estimate for car … seq …' with the reason (a summary the model cannot use: a wrong car class or calibration, or a sensor mounted other than configured)."

  # Poor fits: one estimate in twenty on one server, one in a thousand on another.
  - interval: 1m
    input_series:
      - series: 'paxsense_estimates_total{instance="a", outcome="ok"}'
        values: '0+100x80'
      - series: 'paxsense_estimates_poor_fit_total{instance="a"}'
        values: '0+5x80'
      - series: 'paxsense_estimates_total{instance="b", outcome="ok"}'
        values: '0+1000x80'
      - series: 'paxsense_estimates_poor_fit_total{instance="b"}'
        values: '0+1x80'
    alert_rule_test:
      - eval_time: 20m
        alertname: PaxsenseEstimatesFitPoorly
        exp_alerts: []
      - eval_time: 40m
        alertname: PaxsenseEstimatesFitPoorly
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "5% of passenger estimates fit the model poorly"
              description: "Their spectra are not what the car's model gives (poor_fit in the API): a sensor mounted other than its agent says, a noisy sensor, or a wrong car class or calibration, and those estimates are not to be trusted. The server logs 'car … seq …: its spectrum fits the model poorly' once an hour per car."

  # Uploads holding 90 % of the I/O threads (7.2 s of upload time a second on 8 threads), against
  # a server at 25 % whose other routes are busy (they do not count).
  - interval: 1m
    input_series:
      - series: 'paxsense_http_request_duration_seconds_sum{route="/api/v1/summaries", instance="a"}'
        values: '0+432x40'
      - series: 'paxsense_http_threads{instance="a"}'
        values: '8x40'
      - series: 'paxsense_http_request_duration_seconds_sum{route="/api/v1/summaries", instance="b"}'
        values: '0+120x40'
      - series: 'paxsense_http_request_duration_seconds_sum{route="/api/v1/cars", instance="b"}'
        values: '0+600x40'
      - series: 'paxsense_http_threads{instance="b"}'
        values: '8x40'
    alert_rule_test:
      - eval_time: 10m
        alertname: PaxsenseUploadThreadsBusy
        exp_alerts: []
      - eval_time: 30m
        alertname: PaxsenseUploadThreadsBusy
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "uploads hold 90% of paxsense-server a's I/O threads"
              description: "An upload holds an I/O thread until its commit, so --threads bounds the uploads in flight; when they are all held, agents wait for a thread and the commits share fewer uploads. Raise --threads towards the number of agents uploading at once (docs/performance.md, 'Uploads in flight')."

  # Estimator tables: rebuilt every five minutes (a cache too small), against a few builds at start.
  - interval: 5m
    input_series:
      - series: 'paxsense_estimator_table_builds_total{instance="a"}'
        values: '0+1x20'
      - series: 'paxsense_estimator_table_builds_total{instance="b"}'
        values: '2 4 4 4 4 4 4 4 4 4 4 4 4 4 4 4 4 4 4 4 4'
    alert_rule_test:
      - eval_time: 90m
        alertname: PaxsenseEstimatorTablesRebuilt
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "paxsense-server keeps rebuilding estimator tables"
              description: "The fleet's car classes and sensor positions need more tables than --estimator-cache-mb holds; each rebuild delays uploads by 1-3 s. Raise --estimator-cache-mb."

  # WAL checkpoints failing for good; open files near the limit.
  - interval: 1m
    input_series:
      - series: 'paxsense_wal_checkpoint_failures_total{instance="a"}'
        values: '0+1x90'
      - series: 'process_open_fds{job="paxsense", instance="a"}'
        values: '900x20'
      - series: 'process_max_fds{job="paxsense", instance="a"}'
        values: '1024x20'
    alert_rule_test:
      - eval_time: 20m
        alertname: PaxsenseWalCheckpointsFailing
        exp_alerts: []
      - eval_time: 70m
        alertname: PaxsenseWalCheckpointsFailing
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "paxsense's database write-ahead log is not being checkpointed"
              description: "The WAL file grows until a checkpoint succeeds; a long-running reader (a backup, a sqlite3 shell) can hold it."
      - eval_time: 10m
        alertname: PaxsenseOpenFilesNearLimit
        exp_alerts:
          - exp_labels: {severity: warning, job: paxsense, instance: a}
            exp_annotations:
              summary: "paxsense-server uses 87.89% of its open-file limit"
              description: "Every agent and display connection takes one; raise LimitNOFILE in the unit."

  # Credentials: a certificate ten days from its end (at time 0), tokens and keys about to expire
  # or expired, a refused reload.
  - interval: 1m
    input_series:
      - series: 'paxsense_tls_certificate_expiry_timestamp_seconds{instance="a"}'
        values: '864000x10'
      - series: 'paxsense_tls_certificate_expiry_timestamp_seconds{instance="b"}'
        values: '31536000x10'
      - series: 'paxsense_tls_reload_failures_total{instance="a"}'
        values: '0 0 1 1 1 1 1 1 1 1 1'
      - series: 'paxsense_device_tokens_expiring{instance="a"}'
        values: '0 0 3 3 3 3 3 3 3 3 3'
      - series: 'paxsense_device_tokens_expired{instance="a"}'
        values: '0 0 0 0 1 1 1 1 1 1 1'
      - series: 'paxsense_api_keys_expiring{instance="a"}'
        values: '0 1 1 1 1 1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 5m
        alertname: PaxsenseCertificateExpiring
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "paxsense-server's TLS certificate ends in 9d 23h 55m 0s"
              description: "Renew it and send the server SIGHUP (systemctl reload paxsense-server); agents that pin the key need a renewal with the same key, or the new pin first."
      - eval_time: 5m
        alertname: PaxsenseCertificateReloadFailed
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "a TLS certificate reload was refused; the old certificate is still served"
              description: "The server's log says why (a malformed file, or a key that is not the certificate's)."
      - eval_time: 1m
        alertname: PaxsenseDeviceTokensExpiring
        exp_alerts: []
      - eval_time: 5m
        alertname: PaxsenseDeviceTokensExpiring
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "device tokens that expire within two weeks: 3"
              description: "A car whose token has expired uploads nothing. Replace them (POST /api/v1/devices/{id}/token: the device keeps its id and its spooled summaries); the dashboard names the cars."
      - eval_time: 3m
        alertname: PaxsenseDeviceTokensExpired
        exp_alerts: []
      - eval_time: 5m
        alertname: PaxsenseDeviceTokensExpired
        exp_alerts:
          - exp_labels: {severity: critical, instance: a}
            exp_annotations:
              summary: "device tokens that have expired (their cars upload nothing): 1"
      - eval_time: 5m
        alertname: PaxsenseApiKeysExpiring
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "API keys that expire within two weeks: 1 (GET /api/v1/keys names them)"

  # The fleet: silent cars, a failed sensor, spools dropping, clocks off, slow displays.
  - interval: 1m
    input_series:
      - series: 'paxsense_devices_silent{instance="a"}'
        values: '0 0 2 2 2 2 2 2 2 2 2 2 2 2 2 2 2 2 2 2 2 2 2'
      - series: 'paxsense_devices_sensor_fault{instance="a"}'
        values: '1 1 1 1 1 1 1 1 1 1 1 1 1 1'
      - series: 'paxsense_devices_dropped_summaries{instance="a"}'
        values: '4 4 4 4 4 9 9 9 9 9 9'
      - series: 'paxsense_devices_dropped_summaries{instance="b"}'
        values: '4 4 4 4 4 4 4 4 4 4 4'
      - series: 'paxsense_devices_clock_off{instance="a"}'
        values: '0x40'
      - series: 'paxsense_devices_clock_unsynchronized{instance="a"}'
        values: '1x40'
      - series: 'paxsense_feed_slow_disconnects_total{instance="a"}'
        values: '0+5x20'
    alert_rule_test:
      - eval_time: 10m
        alertname: PaxsenseDevicesSilent
        exp_alerts: []
      - eval_time: 18m
        alertname: PaxsenseDevicesSilent
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "silent cars (no upload and no heartbeat within --device-silent-after): 2"
              description: "No upload and no heartbeat: the agent, its power or its network is down. The dashboard marks the cars as silent; GET /api/v1/devices lists them."
      - eval_time: 5m
        alertname: PaxsenseSensorFault
        exp_alerts: []
      - eval_time: 11m
        alertname: PaxsenseSensorFault
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "cars whose sensor is not working: 1"
              description: "Their agents are up but make no summaries; the dashboard shows each one's sensor status (for example 'failed: i2c …' or 'no samples for 120 s')."
      - eval_time: 8m
        alertname: PaxsenseSpoolsDropping
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "summaries dropped by cars' full spools in the last hour: about 5"
              description: "A spool that is full drops new summaries: the car has been unable to upload for long (spool_max_records / spool_max_mb)."
      - eval_time: 35m
        alertname: PaxsenseDeviceClocksOff
        exp_alerts:
          - exp_labels: {severity: warning, instance: a}
            exp_annotations:
              summary: "cars' clocks are off or not synchronised"
              description: "Their rides carry wrong times; check NTP on the cars the dashboard names."
      - eval_time: 16m
        alertname: PaxsenseFeedClientsFallingBehind
        exp_alerts:
          - exp_labels: {severity: info, instance: a}
            exp_annotations:
              summary: "feed clients disconnected for staying behind in 15 min: about 75"
              description: "Displays on slow links; they reconnect by themselves."
