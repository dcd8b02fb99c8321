openapi: 3.0.3
info:
  title: hydrohil target control API
  version: 0.1.0
  description: |
    Host–target control of a `hydrohil serve --api [ADDR]` real-time target (crate
    `hydrohil-host`). JSON over HTTP/1.1, live signals over WebSocket. The server runs on its
    own threads; commands reach the real-time loop through lock-free SPSC rings of fixed-size
    commands drained at a step boundary, so no call can make the loop wait.

    **Errors** are `{"error": "message"}` with 400 (bad input: unknown name → the name, out
    of range → the range, wrong type), 401 (token), 404 (unknown endpoint / parameter), 405,
    409 (conflicting state), 413 (body larger than 64 KiB), 503 (command ring full).

    **Security.** Binds 127.0.0.1:8080 by default. On a non-loopback address a token is
    required (given with `--token`/`HYDROHIL_TOKEN`, otherwise generated and printed at
    start); on loopback, `--token` turns the requirement on too. Send
    `Authorization: Bearer TOKEN`; a browser may open `/?token=TOKEN` once, which sets the
    `hydrohil_token` cookie (HttpOnly, SameSite=Strict) used by the page's requests and
    WebSocket.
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
  /api/scenario:
    post:
      summary: Load a scenario (a path on the target machine); target not running
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [path]
              properties:
                path: { type: string, example: scenarios/fig9-hil.toml }
                set:
                  type: array
                  items: { type: string }
                  example: ["io.backend=loopback", "arm.m2=40"]
                  description: overrides, as `hydrohil run --set`
      responses:
        "200":
          description: Loaded; the target is idle at t = 0 with the new scenario's values.
          content:
            application/json:
              schema:
                type: object
                properties:
                  loaded: { type: string }
                  state: { type: string, enum: [idle] }
        "400": { $ref: "#/components/responses/BadRequest" }
        "409": { description: "The target is running (stop it first)." }
  /api/start:
    post:
      summary: Start the loop (from the current state; runs until stop, or --duration per start)
      responses:
        "200": { description: "`{\"state\": \"running\"}`" }
        "409": { description: "Already running." }
  /api/stop:
    post:
      summary: Stop the loop (returns once it has stopped, within a period)
      responses:
        "200":
          description: "`{\"state\": \"stopped\"|\"faulted\"|\"idle\", \"was_running\": bool}`"
  /api/reset:
    post:
      summary: Plant back to its initial state at t = 0
      description: |
        Running: a Reset command goes through the rings (plant, references and controller
        reset at the next step boundary; the loop keeps running; clears a frozen plant).
        Not running: the session is rebuilt (statistics restart) and the target is idle.
        Tuned parameters, loads and gains are kept; point-to-point targets are cleared.
      responses:
        "200": { description: "`{\"state\": …}`" }
        "503": { description: "Command ring full." }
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
                properties:
                  params:
                    type: array
                    items: { $ref: "#/components/schemas/Param" }
    put:
      summary: Set parameters at run time (all or nothing)
      description: |
        Every name and value is checked first (unknown name → 400 naming it; not a number →
        400; out of range → 400 with the range), then the resulting plant parameters pass
        the model's full validation and valve fit (`PreparedParams::new`, off the real-time
        thread; → 400 with its message), then the commands are pushed to the rings and
        applied together at one step boundary. Setting `axis.NAME.target` starts a quintic
        point-to-point move of that axis's reference from its current value over
        `axis.NAME.move_time` seconds. Gains need the in-process controller
        (`io.backend = "loopback"`), else 409.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: { type: number }
              example: { "cylinder.mass": 30, "supply.pressure": 1.2e7 }
      responses:
        "200":
          description: "`{\"applied\": {name: value}}`"
        "400": { $ref: "#/components/responses/BadRequest" }
        "409": { description: "Gains on a target with an external controller." }
        "413": { description: "Body larger than 64 KiB." }
        "503": { description: "Command ring full (try again)." }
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
        "404": { description: "Unknown parameter." }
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
                properties:
                  signals:
                    type: array
                    items:
                      type: object
                      properties: { name: { type: string }, unit: { type: string } }
                  stream_rate: { type: number, example: 200 }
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
        upgrade.
      parameters:
        - { name: signals, in: query, required: true, schema: { type: string }, example: "theta1,xp", description: comma-separated names from /api/signals (t is always first) }
        - { name: rate, in: query, schema: { type: number }, example: 50, description: rows per second (default and maximum the stream rate) }
        - { name: format, in: query, schema: { type: string, enum: [json, compact] } }
      responses:
        "101": { description: "Switching protocols." }
        "400": { description: "Unknown signal (named), no signals, bad rate or format, or not a WebSocket request." }
        "503": { description: "Too many subscribers (256)." }
  /api/record:
    get:
      summary: Recording state
      responses:
        "200":
          description: "`{\"active\": bool, \"path\": string|null, \"rows\": n, \"seconds\": s}`"
  /api/record/start:
    post:
      summary: Start recording every stream row to a CSV on the target (run.csv format)
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [path]
              properties: { path: { type: string, example: out/run-api.csv } }
      responses:
        "200": { description: "`{\"recording\": path}`" }
        "400": { description: "No path, or the file cannot be created." }
        "409": { description: "Already recording." }
  /api/record/stop:
    post:
      summary: Stop the recording (file flushed and closed)
      responses:
        "200": { description: "`{\"path\": …, \"rows\": n}`" }
        "409": { description: "No recording active." }
  /:
    get:
      summary: The dashboard (HTML; assets under /assets/)
      security: []
      responses:
        "200": { description: "HTML page." }
components:
  securitySchemes:
    bearer: { type: http, scheme: bearer }
    cookie: { type: apiKey, in: cookie, name: hydrohil_token }
    query: { type: apiKey, in: query, name: token }
  responses:
    BadRequest:
      description: Bad input; the message names the parameter/signal/key and what is allowed.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
          examples:
            unknown: { value: { error: "unknown parameter \"cylinder.masss\"; GET /api/params lists them" } }
            range: { value: { error: "cylinder.mass = -3 is out of range: must be in (0, 100000) kg" } }
            type: { value: { error: "cylinder.mass: expected a number, got \"x\"" } }
    Unauthorized:
      description: "Token required and missing or wrong (`WWW-Authenticate: Bearer`)."
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
  schemas:
    Error:
      type: object
      properties: { error: { type: string } }
    Param:
      type: object
      properties:
        name: { type: string, example: supply.pressure }
        unit: { type: string, example: Pa }
        min: { type: number }
        max: { type: number }
        min_exclusive: { type: boolean }
        max_exclusive: { type: boolean }
        range: { type: string, example: "(0, 1e9) Pa" }
        description: { type: string }
        group: { type: string, enum: [plant, valve, loads, controller, reference] }
        value: { type: number, nullable: true, description: "null: not set (e.g. no target yet: the scenario's reference)" }
    Status:
      type: object
      properties:
        state: { type: string, enum: [idle, running, stopped, faulted] }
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
          properties:
            lower_edges_ns: { type: array, items: { type: integer }, description: "underflow (0), 50 log bins 1 µs … 100 ms, overflow (100 ms)" }
            counts: { type: array, items: { type: integer } }
        watchdog:
          type: object
          properties: { tripped: { type: boolean }, trips: { type: integer } }
        plant_frozen: { type: boolean }
        frames:
          type: object
          description: I/O board command frames (received / accepted / rejected by reason) and sensor frames sent.
        stream:
          type: object
          description: "rows_pushed / rows_dropped by the loop's stream ring, rows_in_hub, subscribers [{id, signals, sent, dropped}]"
        commands:
          type: object
          properties: { sent: { type: integer }, applied: { type: integer }, ring_full: { type: integer } }
        recording: { type: object }
        last_run_end: { type: string, nullable: true }
        dropped_samples: { type: integer, description: stream rows the loop dropped (ring full) }
