openapi: 3.0.3
info:
  title: hydrohil target control API
  version: 0.3.0
  description: |
    Host–target control of a `hydrohil serve --api [ADDR]` real-time target (crate
    `hydrohil-host`). JSON over HTTP/1.1, live signals over WebSocket. The server runs on its
    own threads; commands reach the real-time loop through lock-free SPSC rings of fixed-size
    commands drained at a step boundary, so no call can make the loop wait. This document is
    served by the target itself at `GET /api/openapi.yaml`.

    **Errors** are all `{"error": "message"}` (`Content-Type: application/json`), the
    server's own rejections included: 400 (bad input: unknown name → the name, out of range
    → the range, wrong type, bad JSON, a file name or path that is not allowed), 401 (token
    missing or wrong), 403 (Host or Origin refused), 404 (unknown endpoint, parameter,
    recording or fault id), 405 (method not allowed; the `Allow` header lists the allowed ones), 409
    (conflicting state), 413 (body larger than 64 KiB), 415 (a body or `Content-Type` that
    is not `application/json`), 503 (command ring full, too many subscribers).

    **Security** (docs/security.md). Every request — the dashboard page, its assets, this
    document and the WebSocket included — needs the target's token, on every bind address,
    loopback too. The token is generated per start unless given (`--token` /
    `HYDROHIL_TOKEN`), printed in the dashboard URL `http://ADDR/?token=TOKEN`, and written
    to the runtime file (mode 0600) from which `hydrohil ctl` reads it. Send it as
    `Authorization: Bearer TOKEN` (scripts), or once as `?token=TOKEN` (a browser): that
    answer sets the cookie `hydrohil_token_PORT` (HttpOnly, SameSite=Strict; PORT is the
    target's port, so two targets on one machine keep their own) used by the page's
    requests and WebSocket. `--no-token` (loopback addresses only) turns the token off.
    Whatever the token: a `Host` header that is not an IP address, `localhost` or an
    `--allow-host` name gets 403 (DNS rebinding); a request with an `Origin` header other
    than the dashboard's own (`http://` or `https://` + the Host) gets 403 — cross-site
    requests and WebSocket upgrades alike; an `OPTIONS` (CORS preflight) gets 204 with no
    `Access-Control-Allow-*` header, so no foreign origin is ever granted. The checks run
    in that order (Host, Origin, preflight, token, content type).

    **Files.** Recordings are made by name only (no directories, no `..`, ending in `.csv`)
    in the recordings directory (`--data-dir`, default `./recordings`), never overwriting a
    file, and are downloaded with `GET /api/record/{name}`. Scenarios load only from the
    scenario directories (`--scenario-dir`, default the served scenario's own directory);
    anything else is refused with "not allowed" and nothing of its contents.
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []
  - cookie: []
  - query: []
paths:
  /api/status:
    get:
      summary: Live status of the target
      responses:
        "200":
          description: State and figures (lock-free snapshot of the loop's counters).
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Status" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/scenario:
    post:
      summary: Load a scenario from a scenario directory; target not running
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [path]
              properties:
                path:
                  type: string
                  example: scenarios/fig9-hil.toml
                  description: "A scenario file inside a scenario directory (`--scenario-dir`), absolute or relative to the target's working directory. Anything else: 400 \"not allowed\"."
                set:
                  type: array
                  items: { type: string }
                  example: ["io.backend=loopback", "arm.m2=40"]
                  description: overrides, as `hydrohil run --set` (except `plant`, the scenario names its plant file)
      responses:
        "200":
          description: Loaded; the target is idle at t = 0 with the new scenario's values.
          content:
            application/json:
              schema:
                type: object
                required: [loaded, state]
                properties:
                  loaded: { type: string }
                  state: { type: string, enum: [idle] }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "409": { $ref: "#/components/responses/Conflict" }
        "413": { $ref: "#/components/responses/PayloadTooLarge" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/start:
    post:
      summary: Start the loop (from the current state; runs until stop, or --duration per start)
      responses:
        "200":
          description: Running.
          content:
            application/json:
              schema:
                type: object
                required: [state]
                properties: { state: { type: string, enum: [running] } }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "409": { $ref: "#/components/responses/Conflict" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/stop:
    post:
      summary: Stop the loop (returns once it has stopped, within a period)
      responses:
        "200":
          description: Stopped (or not running).
          content:
            application/json:
              schema:
                type: object
                required: [state, was_running]
                properties:
                  state: { $ref: "#/components/schemas/State" }
                  was_running: { type: boolean }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/reset:
    post:
      summary: Plant back to its initial state at t = 0
      description: |
        Running: a Reset command goes through the rings (plant, references and controller
        reset at the next step boundary; the loop keeps running; clears a frozen plant).
        Not running: the session is rebuilt (statistics restart) and the target is idle.
        Tuned parameters, loads and gains are kept; point-to-point targets are cleared.
      responses:
        "200":
          description: Reset.
          content:
            application/json:
              schema:
                type: object
                required: [state]
                properties: { state: { $ref: "#/components/schemas/State" } }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
        "503": { $ref: "#/components/responses/Unavailable" }
  /api/params:
    get:
      summary: List the tunable parameters
      responses:
        "200":
          description: The table (built once per loaded scenario; also used for validation).
          content:
            application/json:
              schema:
                type: object
                required: [params]
                properties:
                  params:
                    type: array
                    items: { $ref: "#/components/schemas/Param" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
    put:
      summary: Set parameters at run time (all or nothing)
      description: |
        At least one `name: value` pair (`{}` is refused with 400). Every name and value is
        checked first (unknown name → 400 naming it; not a number → 400; out of range → 400
        with the range), then the resulting plant parameters pass the model's full
        validation and valve fit (`PreparedParams::new`, off the real-time thread; → 400
        with its message), then the commands are pushed to the rings and applied together at
        one step boundary. Setting `axis.NAME.target` starts a quintic point-to-point move of
        that axis's reference from its current value over `axis.NAME.move_time` seconds.
        Gains need the in-process controller (`io.backend = "loopback"`), else 409.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              minProperties: 1
              additionalProperties: { type: number }
              example: { "cylinder.mass": 30, "supply.pressure": 1.2e7 }
      responses:
        "200":
          description: The values now in force.
          content:
            application/json:
              schema:
                type: object
                required: [applied]
                properties:
                  applied:
                    type: object
                    additionalProperties: { type: number, nullable: true }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "409": { $ref: "#/components/responses/Conflict" }
        "413": { $ref: "#/components/responses/PayloadTooLarge" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
        "503": { $ref: "#/components/responses/Unavailable" }
  /api/params/{name}:
    get:
      summary: One parameter
      parameters:
        - { name: name, in: path, required: true, schema: { type: string }, example: cylinder.mass }
      responses:
        "200":
          description: The parameter.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Param" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/faults:
    get:
      summary: The faults of the loaded scenario, scripted and live, with ids
      description: |
        Every fault of the session: the scenario's `[[faults]]` (ids 1, 2, … in file order,
        `source: scenario`) and those added through `POST /api/faults` (`source: api`, ids
        after them), each `scheduled`, `active` or `ended` at the target's sim time.
        Loading a scenario, or a reset of a target that is not running (which rebuilds it),
        drops the live faults; a reset while running keeps them (their times are absolute,
        so they switch again at the same sim times).
      responses:
        "200":
          description: The list.
          content:
            application/json:
              schema:
                type: object
                required: [sim_time, faults]
                properties:
                  sim_time: { type: number, description: "[s] the target's sim time the states refer to" }
                  faults:
                    type: array
                    items: { $ref: "#/components/schemas/Fault" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
    post:
      summary: Insert a fault into the running (or idle) target
      description: |
        The body is a scenario `[[faults]]` table as JSON (docs/config.md, section Faults: the same keys,
        the same rules, the same messages; unknown keys are errors, with the key named), with
        one difference: **`start` and `end` are relative to the target's sim time** when the
        request arrives (`start` absent or 0: now; `end` absent: until deleted, reset or the
        end of the run). The answer gives them as absolute sim times. The fault is validated
        and prepared (buffers allocated) here, off the real-time thread, and reaches the
        loop through its lock-free command ring: it takes effect at the next step boundary,
        and the loop allocates nothing. On a target that is not running it waits in the ring
        until `start`. 409: the target holds 32 faults already (the most one run can have);
        503: a ring is full (try again).
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/FaultRequest" }
            example: { type: sensor_offset, signal: theta2, value: 0.05, end: 2.0 }
      responses:
        "201":
          description: The fault, with its id.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Fault" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "409": { $ref: "#/components/responses/Conflict" }
        "413": { $ref: "#/components/responses/PayloadTooLarge" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
        "503": { $ref: "#/components/responses/Unavailable" }
  /api/faults/{id}:
    delete:
      summary: Remove a fault (live or scripted)
      description: The fault leaves the loop at the next step boundary; the plant, sensors and link return to what the remaining faults make them.
      parameters:
        - { name: id, in: path, required: true, schema: { type: integer }, example: 1 }
      responses:
        "200":
          description: The fault removed.
          content:
            application/json:
              schema:
                type: object
                required: [deleted]
                properties:
                  deleted: { $ref: "#/components/schemas/Fault" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
        "503": { $ref: "#/components/responses/Unavailable" }
  /api/signals:
    get:
      summary: Signals one can stream or record (the run.csv columns, SI units)
      responses:
        "200":
          description: Names, units and the stream's rate (one row every rt.record.decimation steps).
          content:
            application/json:
              schema:
                type: object
                required: [signals, stream_rate]
                properties:
                  signals:
                    type: array
                    items:
                      type: object
                      required: [name, unit]
                      properties: { name: { type: string }, unit: { type: string } }
                  stream_rate: { type: number, example: 200 }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/stream:
    get:
      summary: Subscribe to signals (WebSocket)
      description: |
        Upgrade to a WebSocket. The first message is
        `{"type":"hello","id":n,"signals":["t",…],"rate":r,"format":"json"|"compact"}`; then the
        hub sends one frame every 20 ms with the rows due since the last one. JSON:
        `{"type":"data","seq":n,"dropped":d,"rows":[[t, v1, …], …]}` (NaN as null). Compact:
        binary, little-endian `u64 seq, u64 dropped, u32 rows, u32 width`, then rows × width
        f64 (t first). Each subscriber has a bounded queue (16 frames): when it is full (a
        slow client) its frames are dropped and counted in `dropped`; nobody else slows
        down, and the loop never waits. Query errors are answered with 400 before the
        upgrade. An upgrade whose `Origin` is not the dashboard's gets 403 (cross-site
        WebSocket hijacking); browsers send the token cookie with it, other clients the
        `Authorization` header.
      parameters:
        - { name: signals, in: query, required: true, schema: { type: string }, example: "theta1,xp", description: comma-separated names from /api/signals (t is always first) }
        - { name: rate, in: query, schema: { type: number }, example: 50, description: rows per second (default and maximum the stream rate) }
        - { name: format, in: query, schema: { type: string, enum: [json, compact] } }
      responses:
        "101": { description: "Switching protocols." }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
        "503": { $ref: "#/components/responses/Unavailable" }
  /api/record:
    get:
      summary: Recording state and the recordings in the recordings directory
      responses:
        "200":
          description: Recording state.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Recording" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/record/start:
    post:
      summary: Start recording every stream row to a CSV in the recordings directory (run.csv format)
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [name]
              properties:
                name:
                  type: string
                  maxLength: 128
                  pattern: '^[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*\.csv$'
                  example: run-1.csv
                  description: "A file name: letters, digits, `.`, `_`, `-`, not starting with `.`, ending in `.csv`, at most 128 bytes. No directories (400 \"not allowed\"). An existing file is not overwritten (409). Created with mode 0600."
      responses:
        "200":
          description: Recording.
          content:
            application/json:
              schema:
                type: object
                required: [recording]
                properties: { recording: { type: string } }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "409": { $ref: "#/components/responses/Conflict" }
        "413": { $ref: "#/components/responses/PayloadTooLarge" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
        "500": { description: "The file could not be created (disk, permissions).", content: { application/json: { schema: { $ref: "#/components/schemas/Error" } } } }
  /api/record/stop:
    post:
      summary: Stop the recording (file flushed and closed)
      responses:
        "200":
          description: Stopped.
          content:
            application/json:
              schema:
                type: object
                required: [name, rows]
                properties: { name: { type: string }, rows: { type: integer } }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "409": { $ref: "#/components/responses/Conflict" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/record/{name}:
    get:
      summary: Download a recording (CSV, run.csv format)
      parameters:
        - { name: name, in: path, required: true, schema: { type: string }, example: run-1.csv }
      responses:
        "200":
          description: "The file (`Content-Disposition: attachment`)."
          content:
            text/csv:
              schema: { type: string }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /api/openapi.yaml:
    get:
      summary: This document
      responses:
        "200":
          description: docs/api.yaml as built into the target.
          content:
            application/yaml:
              schema: { type: string }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
  /:
    get:
      summary: The dashboard (HTML; assets under /assets/)
      description: |
        Needs the token like every route: open `/?token=TOKEN` (the URL the target prints)
        once; the answer sets the `hydrohil_token_PORT` cookie, and the page removes the
        token from the address bar. Without a token (and without the cookie): 401.
      responses:
        "200":
          description: HTML page.
          content:
            text/html:
              schema: { type: string }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
components:
  securitySchemes:
    bearer: { type: http, scheme: bearer, description: "The target's token (printed at start, in the runtime file)." }
    cookie: { type: apiKey, in: cookie, name: hydrohil_token_8080, description: "Set by a `?token=` answer; the name ends in the target's port (8080 by default)." }
    query: { type: apiKey, in: query, name: token, description: "Accepted on any route; the answer sets the cookie." }
  responses:
    BadRequest:
      description: Bad input; the message names the parameter/signal/key/file and what is allowed.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
          examples:
            unknown: { value: { error: "unknown parameter \"cylinder.masss\"; GET /api/params lists them" } }
            range: { value: { error: "cylinder.mass = -3 is out of range: must be in (0, 100000) kg" } }
            type: { value: { error: "cylinder.mass: expected a number, got \"x\"" } }
            file: { value: { error: "not allowed: scenarios load only from the scenario directories (/srv/hil/scenarios; serve --scenario-dir)" } }
            fault: { value: { error: "POST /api/faults: value = (missing): sensor_offset needs a value: the offset added, in the signal's SI unit (any finite number)" } }
    Unauthorized:
      description: "Token missing or wrong (`WWW-Authenticate: Bearer`)."
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    Forbidden:
      description: "The Host header does not name this target, or the Origin is not the dashboard's (or, for a download, the name is not a regular file)."
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    NotFound:
      description: Unknown endpoint, parameter, recording or fault id.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    Conflict:
      description: "Conflicting state: running (stop it first), already running, already recording, no recording active, the file exists, gains on a target with an external controller, 32 faults already."
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    PayloadTooLarge:
      description: Body larger than 64 KiB.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    UnsupportedMediaType:
      description: "A body, or a Content-Type, that is not application/json (form and text/plain bodies are refused, also on endpoints without a body)."
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    Unavailable:
      description: "Command ring full (try again), or too many subscribers (256)."
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
  schemas:
    Error:
      type: object
      required: [error]
      properties: { error: { type: string } }
    State: { type: string, enum: [idle, running, stopped, faulted] }
    Param:
      type: object
      required: [name, unit, min, max, min_exclusive, max_exclusive, range, description, group, value]
      properties:
        name: { type: string, example: supply.pressure }
        unit: { type: string, example: Pa }
        min: { type: number }
        max: { type: number, nullable: true, description: "null: no upper bound (+∞), e.g. the valve.datasheet.* figures, range (0, inf)" }
        min_exclusive: { type: boolean }
        max_exclusive: { type: boolean }
        range: { type: string, example: "(0, 1e9) Pa" }
        description: { type: string }
        group: { type: string, enum: [plant, valve, loads, controller, reference] }
        value: { type: number, nullable: true, description: "null: not set (e.g. no target yet: the scenario's reference)" }
    Recording:
      type: object
      required: [active, name, rows, seconds, files]
      properties:
        active: { type: boolean }
        name: { type: string, nullable: true, description: "the active recording, else the last one (null: none yet)" }
        rows: { type: integer }
        seconds: { type: number, description: "[s] since the active recording started (0 when none is active)" }
        files:
          type: array
          description: the recordings in the recordings directory, by name
          items:
            type: object
            required: [name, bytes]
            properties: { name: { type: string }, bytes: { type: integer } }
    FaultRequest:
      type: object
      description: "A `[[faults]]` table (docs/config.md, section Faults), times relative to now."
      required: [type]
      additionalProperties: false
      properties:
        type: { type: string, enum: [sensor_stuck, sensor_offset, sensor_gain, sensor_noise, sensor_drift, sensor_dropout, sensor_delay, supply_pressure, valve_stuck, valve_leak, internal_leak, external_leak, bulk_modulus, load_step, frame_loss, link_delay] }
        signal: { type: string, description: "sensor faults: a sensor signal (theta1, p1a, …); valve faults: valve1..3; internal_leak, load_step: an axis; external_leak: a chamber; others: none" }
        start: { type: number, minimum: 0, description: "[s] after the target's sim time now (default 0)" }
        end: { type: number, description: "[s] after now, > start (absent: until deleted)" }
        value: { type: number, description: "meaning and range per type, SI units (docs/config.md, section Faults)" }
        ramp: { type: number, minimum: 0, description: "supply_pressure only: [s] to reach the new pressure" }
        seed: { type: integer, minimum: 0, description: "sensor_noise, frame_loss only" }
        rail: { type: string, enum: [high, low], description: "sensor_dropout only (absent: 0 V)" }
    Fault:
      type: object
      required: [id, type, signal, start, end, value, ramp, seed, rail, source, state]
      properties:
        id: { type: integer }
        type: { type: string }
        signal: { type: string, nullable: true }
        start: { type: number, description: "[s] absolute sim time" }
        end: { type: number, nullable: true, description: "[s] absolute sim time (null: open-ended)" }
        value: { type: number, nullable: true }
        ramp: { type: number, nullable: true }
        seed: { type: integer, nullable: true }
        rail: { type: string, nullable: true }
        source: { type: string, enum: [scenario, api] }
        state: { type: string, enum: [scheduled, active, ended] }
    Status:
      type: object
      required: [state, scenario, sim_time, period, periods_elapsed, steps_done, periods_skipped, overruns, tet_last_ns, tet_mean_ns, tet_max_ns, lateness_last_ns, lateness_max_ns, lateness_histogram, watchdog, plant_frozen, frames, stream, commands, recording, faults, last_run_end, dropped_samples]
      properties:
        state: { $ref: "#/components/schemas/State" }
        scenario: { type: string }
        sim_time: { type: number, description: "[s]" }
        period: { type: number, description: "[s]" }
        periods_elapsed: { type: integer }
        steps_done: { type: integer }
        periods_skipped: { type: integer, description: "steps_done + periods_skipped (+ frozen) = periods_elapsed" }
        overruns: { type: integer }
        tet_last_ns: { type: integer }
        tet_mean_ns: { type: integer }
        tet_max_ns: { type: integer }
        lateness_last_ns: { type: integer }
        lateness_max_ns: { type: integer }
        lateness_histogram:
          type: object
          required: [lower_edges_ns, counts]
          properties:
            lower_edges_ns: { type: array, items: { type: integer }, description: "underflow (0), 50 log bins 1 µs … 100 ms, overflow (100 ms)" }
            counts: { type: array, items: { type: integer } }
        watchdog:
          type: object
          required: [tripped, trips]
          properties: { tripped: { type: boolean }, trips: { type: integer } }
        plant_frozen: { type: boolean }
        frames:
          type: object
          description: "The I/O board's frames (docs/protocol.md): command frames from the controller and sensor frames to it."
          required: [received, accepted, rejected, rejected_by_reason, sent, send_dropped]
          properties:
            received: { type: integer, description: command datagrams received }
            accepted: { type: integer, description: "command frames that passed validation and were applied" }
            rejected: { type: integer, description: the sum of rejected_by_reason }
            rejected_by_reason:
              type: object
              description: rejected command frames by the decoder's reason (docs/protocol.md, "Validation")
              required: [bad_magic, bad_version, wrong_kind, truncated, oversized, channel_count, stale, duplicate, non_finite, unknown_source, bad_framing, bad_crc]
              additionalProperties: false
              properties:
                bad_magic: { type: integer, description: the magic number is not the protocol's }
                bad_version: { type: integer, description: an unknown protocol version }
                wrong_kind: { type: integer, description: "a sensor frame where a command frame belongs" }
                truncated: { type: integer, description: shorter than its header or its channel count says }
                oversized: { type: integer, description: longer than its channel count says }
                channel_count: { type: integer, description: "not the number of command channels of the [io] map" }
                stale: { type: integer, description: a sequence number older than the last accepted one }
                duplicate: { type: integer, description: the last accepted sequence number again }
                non_finite: { type: integer, description: a NaN or infinite value }
                unknown_source: { type: integer, description: from an address other than the configured peer }
                bad_framing: { type: integer, description: "(serial) not a valid COBS block between two 0x00 delimiters" }
                bad_crc: { type: integer, description: "(serial) the CRC-16/CCITT-FALSE does not match" }
            sent: { type: integer, description: sensor frames sent }
            send_dropped: { type: integer, description: "sensor frames the socket did not take (buffer full); the loop never waits" }
        stream:
          type: object
          required: [rows_pushed, rows_dropped, rows_in_hub, subscribers]
          properties:
            rows_pushed: { type: integer, description: rows the loop pushed into its stream ring }
            rows_dropped: { type: integer, description: rows the loop dropped (ring full) }
            rows_in_hub: { type: integer, description: rows the hub has taken from the ring }
            subscribers:
              type: array
              items:
                type: object
                required: [id, signals, sent, dropped]
                properties:
                  id: { type: integer }
                  signals: { type: integer, description: "signals subscribed (t not counted)" }
                  sent: { type: integer, description: frames queued for it }
                  dropped: { type: integer, description: frames dropped (its queue was full) }
        commands:
          type: object
          required: [sent, applied, ring_full]
          properties: { sent: { type: integer }, applied: { type: integer }, ring_full: { type: integer } }
        recording: { $ref: "#/components/schemas/Recording" }
        faults:
          type: array
          description: "the faults active at sim_time (scripted and live; GET /api/faults lists all)"
          items: { $ref: "#/components/schemas/Fault" }
        last_run_end: { type: string, nullable: true }
        dropped_samples: { type: integer, description: stream rows the loop dropped (ring full) }
