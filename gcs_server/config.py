"""The GCS settings: one typed object, read once at the composition root.

Every field comes from the environment as ``SKYDROP_<NAME>`` (or a ``.env``
file in the working directory); the CLI passes its flags as overrides.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

#: The repository checkout this package lives in (editable install / source tree).
SOURCE_ROOT = Path(__file__).resolve().parents[1]


class Settings(BaseSettings):
    model_config = SettingsConfigDict(
        env_prefix="SKYDROP_", env_file=".env", extra="ignore", validate_default=True
    )

    # --- storage and serving
    data_dir: Path = Field(
        default=Path("data"), description="folder for the default SQLite database and other state"
    )
    database_url: str = Field(
        default="",
        description="SQLAlchemy URL; sqlite:///… or postgresql://…; empty: a SQLite file in the data folder",
    )
    host: str = Field(default="127.0.0.1", description="address the server listens on")
    port: int = Field(default=8000, ge=1, le=65535, description="TCP port the server listens on")
    web_dir: Path = Field(
        default=SOURCE_ROOT / "gcs_web" / "dist",
        description="built browser UI served at / (single-page-app fallback to index.html)",
    )
    redis_url: str = Field(
        default="",
        description="Redis URL for sharing telemetry between GCS processes; empty: in-process",
    )
    redis_prefix: str = Field(
        default="skydrop:",
        min_length=1,
        max_length=64,
        description="prefix of this deployment's Redis pub/sub channels (several deployments can share one Redis)",
    )
    log_level: str = Field(
        default="info", pattern="^(debug|info|warning|error)$", description="log level"
    )
    log_json: bool = Field(default=False, description="log JSON lines instead of key=value text")

    # --- accounts and sessions
    admin_password: str = Field(
        default="",
        description="password `make demo` gives the admin account; empty: generated and printed once",
    )
    session_ttl_s: int = Field(
        default=12 * 3600, ge=60, le=30 * 24 * 3600, description="login session lifetime, seconds"
    )
    cookie_secure: bool = Field(
        default=False, description="mark the session cookie Secure (set when served over HTTPS)"
    )
    login_max_failures: int = Field(
        default=5, ge=1, le=100, description="failed logins per user and client before throttling"
    )
    login_window_s: int = Field(
        default=300,
        ge=1,
        le=86400,
        description="window in which failed logins are counted, seconds",
    )
    argon2_time_cost: int = Field(
        default=3, ge=1, le=10, description="argon2id iterations for password hashes"
    )
    argon2_memory_kib: int = Field(
        default=65536, ge=1024, le=1048576, description="argon2id memory for password hashes, KiB"
    )

    # --- request limits
    max_body_bytes: int = Field(
        default=1024 * 1024,
        ge=1024,
        le=64 * 1024 * 1024,
        description="largest accepted request body, bytes",
    )

    # --- route validation
    alt_amsl_min_m: float = Field(
        default=-450.0,
        ge=-500.0,
        le=9000.0,
        description="lowest accepted delivery point altitude AMSL, m",
    )
    alt_amsl_max_m: float = Field(
        default=5000.0,
        ge=-500.0,
        le=9000.0,
        description="highest accepted delivery point altitude AMSL, m",
    )
    max_height_above_start_m: float = Field(
        default=120.0,
        gt=0.0,
        le=1000.0,
        description="highest point of a route above its start point dp_1, m",
    )
    min_point_spacing_m: float = Field(
        default=1.0,
        gt=0.0,
        le=100.0,
        description="smallest distance between consecutive delivery points, m",
    )
    max_route_points: int = Field(
        default=200, ge=2, le=200, description="most delivery points in one route"
    )
    landing_allowance_s: float = Field(
        default=60.0,
        ge=0.0,
        le=900.0,
        description="time budgeted for each landing (marker search and slow descent), s",
    )

    # --- airspace (zones and obstacles)
    zone_horizontal_buffer_m: float = Field(
        default=10.0,
        ge=0.0,
        le=1000.0,
        description="a route keeps at least this far from a keep-out zone or obstacle sideways (and inside a keep-in area's edge), m",
    )
    zone_vertical_buffer_m: float = Field(
        default=5.0,
        ge=0.0,
        le=1000.0,
        description="a route keeps at least this far above or below a zone's ceiling or floor, m",
    )
    zone_max_vertices: int = Field(
        default=500, ge=3, le=10000, description="most vertices in one zone polygon"
    )

    max_parcel_weight_kg: float = Field(
        default=5.0, gt=0.0, le=1000.0, description="heaviest parcel accepted at registration, kg"
    )

    # --- defaults for newly registered vehicles (the paper's hexacopter)
    vehicle_flight_time_s: float = Field(
        default=21 * 60.0, gt=0.0, le=36000.0, description="flight time on one battery, s"
    )
    vehicle_cruise_speed_m_s: float = Field(
        default=10.0, gt=0.0, le=50.0, description="horizontal cruise speed, m/s"
    )
    vehicle_climb_speed_m_s: float = Field(
        default=2.5, gt=0.0, le=20.0, description="climb speed, m/s"
    )
    vehicle_descent_speed_m_s: float = Field(
        default=1.5, gt=0.0, le=20.0, description="descent speed, m/s"
    )
    vehicle_max_payload_kg: float = Field(
        default=5.0, gt=0.0, le=100.0, description="largest parcel weight, kg"
    )
    vehicle_battery_reserve_pct: float = Field(
        default=20.0, ge=0.0, lt=100.0, description="battery kept in reserve, % of flight time"
    )

    # --- fleet and dispatch
    turnaround_s: float = Field(
        default=300.0,
        ge=0.0,
        le=86400.0,
        description="a vehicle is in turnaround (battery swap or charge) this long after landing, s",
    )
    turnaround_battery_pct: float = Field(
        default=95.0,
        ge=0.0,
        le=100.0,
        description="a vehicle in turnaround reporting at least this battery is available at once, %",
    )
    dispatch_cruise_height_m: float = Field(
        default=30.0,
        gt=0.0,
        le=500.0,
        description="dispatch routes cruise this high above the vehicle's home pad, m",
    )

    # --- deconfliction of concurrent deliveries
    deconfliction_horizontal_m: float = Field(
        default=25.0,
        ge=0.0,
        le=5000.0,
        description="half-width of a delivery's 4-D volume around its route, m",
    )
    deconfliction_vertical_m: float = Field(
        default=10.0,
        ge=0.0,
        le=1000.0,
        description="half-height of a delivery's 4-D volume around its route, m",
    )
    deconfliction_time_margin_s: float = Field(
        default=30.0,
        ge=0.0,
        le=3600.0,
        description="each leg's time window is widened by this on both sides (start delays, slow legs), s",
    )

    # --- tactical separation of vehicles in flight
    separation_horizontal_m: float = Field(
        default=30.0,
        gt=0.0,
        le=5000.0,
        description="two vehicles in flight closer than this sideways, and than the vertical minimum in height, have lost separation, m",
    )
    separation_vertical_m: float = Field(
        default=15.0,
        gt=0.0,
        le=1000.0,
        description="vertical separation minimum between two vehicles in flight, m",
    )
    separation_hysteresis_m: float = Field(
        default=5.0,
        ge=0.0,
        le=1000.0,
        description="separation is regained only this far beyond either minimum, so position noise at the edge raises no new alarm, m",
    )

    # --- agent link (used by gcs_server.link)
    command_timeout_s: float = Field(
        default=10.0,
        gt=0.0,
        le=600.0,
        description="a command without result after this is timed out, s",
    )
    telemetry_stale_s: float = Field(
        default=3.0, gt=0.0, le=600.0, description="a vehicle whose telemetry is older is stale, s"
    )
    telemetry_offline_s: float = Field(
        default=15.0, gt=0.0, le=3600.0, description="a vehicle silent for longer is offline, s"
    )
    # A message waits at most a tick: fanout_bench (500 agents to 20 browsers) p99 40-49 ms at
    # 30 Hz, 17-26 ms at 100 Hz for ~5 % more GCS CPU (docs/benchmarks.md).
    live_frame_hz: float = Field(
        default=30.0,
        ge=1.0,
        le=100.0,
        description="how often each GCS process sends its live news to browsers: one frame a tick with "
        "each changed vehicle's latest telemetry and every other message, Hz",
    )

    # --- browser UI
    map_tile_url: str = Field(
        default="",
        description="XYZ tile URL template for the map, e.g. http://tiles.local/{z}/{x}/{y}.png; empty: no tiles",
    )

    map_mbtiles_path: Path | None = Field(
        default=None,
        description="MBTiles file of raster tiles the GCS serves at /api/tiles/{z}/{x}/{y} for the map (overrides map_tile_url)",
    )

    @model_validator(mode="after")
    def _consistent(self) -> Settings:
        if self.alt_amsl_min_m >= self.alt_amsl_max_m:
            raise ValueError("alt_amsl_min_m must be below alt_amsl_max_m")
        if self.telemetry_stale_s >= self.telemetry_offline_s:
            raise ValueError("telemetry_stale_s must be below telemetry_offline_s")
        if not self.database_url:
            self.database_url = f"sqlite:///{(self.data_dir / 'skydrop.sqlite3').as_posix()}"
        return self
