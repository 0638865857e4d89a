/* Generated from skydrop_contracts by `npm run gen:types` (scripts/dump_schema.py). Do not edit. */

export type SkydropContracts =
  | AgentState
  | AirborneState
  | ApplyOut
  | ApplyRequest
  | AssignmentIn
  | AssignmentOut
  | AuditOut
  | CircleGeometry
  | CommandAction
  | CommandCreate
  | CommandOut
  | CommandStatus
  | CurrentDelivery
  | DeliveryCreate
  | DeliveryDetail
  | DeliveryOut
  | DeliveryStatus
  | DeliverySummary
  | EndedDeliveryStatus
  | ErrorOut
  | EventKind
  | EventOut
  | FleetVehicle
  | FlightLimits
  | GeoPoint
  | GpsFix
  | HealthOut
  | LandingSettings
  | LatLon
  | LinkHealth
  | LiveCommand
  | LiveDelivery
  | LiveDropped
  | LiveEvent
  | LiveFrame
  | LivePresence
  | LiveSnapshot
  | LiveState
  | LiveSubscribe
  | LiveTelemetry
  | LoginOut
  | LoginRequest
  | OperatorAction
  | OpsStatus
  | OpsStatusUpdate
  | PadCreate
  | PadOut
  | PageAuditOut
  | PageDeliverySummary
  | PageParcelOut
  | PageUserOut
  | PageVehicleOut
  | PageZoneOut
  | ParcelCreate
  | ParcelOut
  | ParcelStatus
  | ParcelUpdate
  | PasswordChange
  | PlanOut
  | PlanRequest
  | PolygonGeometry
  | QueuedParcelOut
  | Role
  | RouteCheckOut
  | RouteIn
  | RoutePlanIn
  | SnapshotRequested
  | StartOut
  | Telemetry
  | TerminalState
  | TrackPointOut
  | UiConfigOut
  | UnplacedOut
  | UserCreate
  | UserOut
  | UserUpdate
  | VehicleCreate
  | VehicleOut
  | VehicleRegistered
  | VehicleStatus
  | VehicleUpdate
  | ZoneImportOut
  | ZoneIn
  | ZoneKind
  | ZoneOut;
/**
 * The agent's delivery state machine (docs/architecture.md).
 */
export type AgentState =
  | "idle"
  | "ready"
  | "takeoff"
  | "enroute"
  | "approach"
  | "precision_landing"
  | "position_landing"
  | "landed"
  | "releasing"
  | "return_takeoff"
  | "returning"
  | "home_landing"
  | "completed"
  | "hold"
  | "emergency_landing"
  | "return_home"
  | "aborted"
  | "failed";
/**
 * Agent states in which the agent is flying the vehicle (``hold`` is kept apart).
 */
export type AirborneState =
  | "takeoff"
  | "enroute"
  | "approach"
  | "precision_landing"
  | "position_landing"
  | "return_takeoff"
  | "returning"
  | "home_landing"
  | "emergency_landing"
  | "return_home";
export type CommandAction = "start" | "hold" | "resume" | "land" | "return_home" | "abort";
/**
 * Commands an operator sends to a delivery under way (``start`` has its own endpoint).
 */
export type OperatorAction = "hold" | "resume" | "land" | "return_home" | "abort";
export type CommandStatus = "pending" | "succeeded" | "failed" | "timed_out";
/**
 * Coarse life of a delivery as the GCS stores it; the agent's fine state is ``AgentState``.
 */
export type DeliveryStatus =
  | "planned"
  | "starting"
  | "in_flight"
  | "returning"
  | "completed"
  | "returned"
  | "aborted"
  | "failed"
  | "cancelled";
export type EventKind =
  | "state_changed"
  | "preflight"
  | "mission_uploaded"
  | "waypoint_reached"
  | "marker_detected"
  | "marker_lost"
  | "marker_reacquired"
  | "landing_estimate"
  | "landing_decision"
  | "landed"
  | "drop_decision"
  | "parcel_released"
  | "delivery_confirmed"
  | "landing_result"
  | "external_mode_change"
  | "geofence_breach"
  | "fence_updated"
  | "airspace_changed"
  | "obstacle_detected"
  | "separation"
  | "gcs_link"
  | "autopilot_link"
  | "warning"
  | "error";
export type ParcelStatus =
  "registered" | "assigned" | "in_flight" | "delivered" | "returned" | "failed" | "cancelled";
/**
 * What the vehicle can be used for, besides its link (``VehicleStatus``).
 */
export type OpsStatus = "available" | "in_flight" | "turnaround" | "maintenance";
export type VehicleStatus = "offline" | "stale" | "online";
/**
 * Delivery statuses that are final.
 */
export type EndedDeliveryStatus = "completed" | "returned" | "aborted" | "failed" | "cancelled";
export type GpsFix = "none" | "2d" | "3d" | "dgps" | "rtk_float" | "rtk_fixed";
export type LiveFrame = (
  | LiveTelemetry
  | LivePresence
  | LiveEvent
  | LiveCommand
  | LiveDelivery
  | LiveSnapshot
  | LiveDropped
  | LiveState
)[];
export type Role = "admin" | "operator" | "viewer";
export type ZoneKind = "keep_out" | "keep_in" | "obstacle";
/**
 * Agent states that end a delivery.
 */
export type TerminalState = "completed" | "aborted" | "failed";

export interface ApplyOut {
  /**
   * the planned deliveries, in the order asked
   */
  delivery_ids: number[];
}
export interface ApplyRequest {
  /**
   * @minItems 1
   * @maxItems 1000
   */
  assignments: [AssignmentIn, ...AssignmentIn[]];
}
export interface AssignmentIn {
  parcel_id: number;
  vehicle_id: number;
}
export interface AssignmentOut {
  /**
   * home pad to destination pad, horizontal
   */
  distance_m: number;
  pad_id: number;
  parcel_id: number;
  /**
   * dp_1 (home pad) … dp_n (destination pad)
   */
  points: GeoPoint[];
  /**
   * estimated, out and back with both landings
   */
  round_trip_s: number;
  tracking_code: string;
  /**
   * the vehicle's flight time with the reserve kept
   */
  usable_s: number;
  vehicle_id: number;
  vehicle_name: string;
  why: string;
}
/**
 * A WGS-84 point: ``lat``/``lon`` in degrees, ``alt_amsl`` in metres above mean sea level.
 */
export interface GeoPoint {
  /**
   * altitude above mean sea level, metres
   */
  alt_amsl: number;
  /**
   * latitude, degrees (WGS-84)
   */
  lat: number;
  /**
   * longitude, degrees (WGS-84)
   */
  lon: number;
}
export interface AuditOut {
  action: string;
  actor: string;
  at: string;
  detail: {
    [k: string]: unknown | undefined;
  };
  entity_id: string | null;
  entity_type: string;
  id: number;
  user_id: number | null;
}
export interface CircleGeometry {
  center: LatLon;
  /**
   * metres
   */
  radius_m: number;
  type: "circle";
}
export interface LatLon {
  /**
   * latitude, degrees (WGS-84)
   */
  lat: number;
  /**
   * longitude, degrees (WGS-84)
   */
  lon: number;
}
export interface CommandCreate {
  action: OperatorAction;
}
export interface CommandOut {
  action: CommandAction;
  answered_at: string | null;
  command_id: string;
  delivery_id: number;
  id: number;
  issued_at: string;
  issued_by_id: number | null;
  result_message: string;
  status: CommandStatus;
  vehicle_id: number;
}
export interface CurrentDelivery {
  agent_state: AgentState | null;
  estimated_flight_time_s: number;
  id: number;
  /**
   * share of the estimated flight time flown, 0..1 (0 before the start)
   */
  progress: number;
  started_at: string | null;
  status: DeliveryStatus;
}
export interface DeliveryCreate {
  landing?: LandingSettings;
  parcel_id: number;
  /**
   * delivery points dp_1..dp_n: dp_1 the start (home pad), dp_n the destination marker; altitudes AMSL
   *
   * @maxItems 1000
   */
  points: GeoPoint[];
  vehicle_id: number;
}
export interface LandingSettings {
  drop_tolerance_m: number;
  marker_size_m: number;
  on_marker_not_found: "position_land" | "search";
  use_vision: boolean;
}
export interface DeliveryDetail {
  agent_state: AgentState | null;
  commands: CommandOut[];
  created_at: string;
  created_by_id: number | null;
  ended_at: string | null;
  /**
   * out and back, with both landings
   */
  estimated_flight_time_s: number;
  events: EventOut[];
  id: number;
  landing: LandingSettings;
  landing_error_m: number | null;
  landing_result: {
    [k: string]: unknown | undefined;
  } | null;
  parcel: ParcelOut;
  parcel_id: number;
  points: GeoPoint[];
  result: string;
  /**
   * one way, horizontal
   */
  route_length_m: number;
  started_at: string | null;
  started_by_id: number | null;
  status: DeliveryStatus;
  track: TrackPointOut[];
  /**
   * the parcel's
   */
  tracking_code: string;
  vehicle: VehicleOut;
  vehicle_id: number;
  vehicle_name: string;
}
export interface EventOut {
  agent_state: AgentState;
  body: {
    [k: string]: unknown | undefined;
  };
  event_id: string;
  id: number;
  kind: EventKind;
  message: string;
  received_at: string;
  seq: number;
  ts: string;
}
export interface ParcelOut {
  created_at: string;
  description: string;
  destination_pad_id: number | null;
  height_m: number | null;
  id: number;
  length_m: number | null;
  priority: number;
  recipient_address: string;
  recipient_name: string;
  recipient_phone: string;
  sender_name: string;
  sender_phone: string;
  status: ParcelStatus;
  status_changed_at: string;
  tracking_code: string;
  updated_at: string;
  weight_kg: number;
  width_m: number | null;
}
export interface TrackPointOut {
  agent_state: AgentState | null;
  alt_amsl: number;
  alt_rel: number | null;
  battery_pct: number | null;
  battery_v: number | null;
  flight_mode: string | null;
  heading_rad: number | null;
  lat: number;
  lon: number;
  speed_m_s: number | null;
  ts: string;
}
export interface VehicleOut {
  agent_version: string | null;
  /**
   * the battery the agent last reported, %
   */
  battery_pct: number | null;
  battery_reserve_pct: number;
  climb_speed_m_s: number;
  created_at: string;
  cruise_speed_m_s: number;
  descent_speed_m_s: number;
  description: string;
  disabled: boolean;
  flight_time_s: number;
  home: GeoPoint;
  id: number;
  last_seen_at: string | null;
  max_payload_kg: number;
  name: string;
  ops_changed_at: string;
  /**
   * why it is in maintenance; empty otherwise
   */
  ops_reason: string;
  ops_status: OpsStatus;
  status: VehicleStatus;
}
export interface DeliveryOut {
  agent_state: AgentState | null;
  created_at: string;
  created_by_id: number | null;
  ended_at: string | null;
  /**
   * out and back, with both landings
   */
  estimated_flight_time_s: number;
  id: number;
  landing: LandingSettings;
  landing_error_m: number | null;
  landing_result: {
    [k: string]: unknown | undefined;
  } | null;
  parcel_id: number;
  points: GeoPoint[];
  result: string;
  /**
   * one way, horizontal
   */
  route_length_m: number;
  started_at: string | null;
  started_by_id: number | null;
  status: DeliveryStatus;
  /**
   * the parcel's
   */
  tracking_code: string;
  vehicle_id: number;
  vehicle_name: string;
}
export interface DeliverySummary {
  agent_state: AgentState | null;
  created_at: string;
  created_by_id: number | null;
  ended_at: string | null;
  /**
   * out and back, with both landings
   */
  estimated_flight_time_s: number;
  id: number;
  landing_error_m: number | null;
  parcel_id: number;
  result: string;
  /**
   * one way, horizontal
   */
  route_length_m: number;
  started_at: string | null;
  started_by_id: number | null;
  status: DeliveryStatus;
  /**
   * the parcel's
   */
  tracking_code: string;
  vehicle_id: number;
  vehicle_name: string;
}
/**
 * Every 4xx answer: a human-readable message, plus specifics where they help.
 */
export interface ErrorOut {
  detail: string;
  errors?:
    | {
        [k: string]: unknown | undefined;
      }[]
    | null;
}
export interface FleetVehicle {
  /**
   * the delivery it is flying, else its next planned one
   */
  delivery: CurrentDelivery | null;
  vehicle: VehicleOut;
}
/**
 * A vehicle's flight envelope; omitted fields take the configured defaults (the paper's hexacopter).
 */
export interface FlightLimits {
  battery_reserve_pct?: number | null;
  climb_speed_m_s?: number | null;
  cruise_speed_m_s?: number | null;
  descent_speed_m_s?: number | null;
  /**
   * flight time on one battery, s
   */
  flight_time_s?: number | null;
  max_payload_kg?: number | null;
}
export interface HealthOut {
  database: string;
  status: string;
  version: string;
}
/**
 * Health of one vehicle's agent link, as the GCS sees it over a sliding window.
 */
export interface LinkHealth {
  /**
   * the agent's own link to the autopilot, from its latest telemetry
   */
  autopilot_connected?: boolean | null;
  /**
   * the agent's WebSocket is up (on some GCS process)
   */
  connected: boolean;
  connected_since?: string | null;
  /**
   * GCS link round trip as the agent measures it (Telemetry.gcs_link_latency_ms)
   */
  latency_ms?: number | null;
  /**
   * telemetry lost over the window, from Telemetry.seq gaps
   */
  loss_pct?: number | null;
  /**
   * events the agent still holds unacked
   */
  outbox_pending?: number | null;
  /**
   * telemetry received per second over the window
   */
  rate_hz?: number | null;
  /**
   * median agent send → GCS receive time over the window; includes any clock offset
   */
  transit_ms?: number | null;
  /**
   * length of the window the figures cover
   */
  window_s: number;
}
/**
 * A command's status: on creation (pending), on its result and on timeout.
 */
export interface LiveCommand {
  action: CommandAction;
  command_id: string;
  created_at: string;
  delivery_id: number | null;
  message: string;
  status: CommandStatus;
  type: "command";
  updated_at: string;
  vehicle_id: number;
}
/**
 * A delivery's status (and its parcel's) after it changed.
 */
export interface LiveDelivery {
  /**
   * the agent state that caused the change
   */
  agent_state?: AgentState | null;
  delivery_id: number;
  parcel_id: number | null;
  parcel_status: ParcelStatus | null;
  status: DeliveryStatus;
  type: "delivery";
  updated_at: string;
  vehicle_id: number | null;
}
/**
 * This browser read too slowly: ``count`` telemetry samples in its waiting frames were
 * superseded by newer ones of the same vehicles.
 */
export interface LiveDropped {
  count: number;
  type: "dropped";
}
/**
 * An agent event, sent once when the GCS first stores it.
 */
export interface LiveEvent {
  body: {
    [k: string]: unknown | undefined;
  };
  delivery_id: number | null;
  /**
   * the agent's message id of the event (unique)
   */
  event_id: string;
  kind: EventKind;
  message: string;
  /**
   * GCS time of first receipt (UTC)
   */
  received_at: string;
  /**
   * agent-wide event counter
   */
  seq: number;
  state: AgentState;
  /**
   * agent time of the event (UTC)
   */
  ts: string;
  type: "event";
  vehicle_id: number;
}
/**
 * A vehicle's newest telemetry since the previous frame, exactly as its agent sent it.
 */
export interface LiveTelemetry {
  /**
   * when the GCS received it (UTC)
   */
  received_at: string;
  telemetry: Telemetry;
  type: "telemetry";
  vehicle_id: number;
}
export interface Telemetry {
  alt_amsl_m?: number | null;
  /**
   * altitude above the home position
   */
  alt_rel_m?: number | null;
  armed?: boolean | null;
  autopilot_connected: boolean;
  battery_pct?: number | null;
  battery_v?: number | null;
  delivery_id?: number | null;
  /**
   * PX4 flight mode name, e.g. MISSION
   */
  flight_mode?: string | null;
  gcs_link_latency_ms?: number | null;
  gps_fix?: GpsFix | null;
  gps_satellites?: number | null;
  /**
   * course over ground / vehicle heading, 0 = north
   */
  heading_rad?: number | null;
  id?: string;
  in_air?: boolean | null;
  lat_deg?: number | null;
  lon_deg?: number | null;
  /**
   * current landing estimate of the marker
   */
  marker_estimate?: GeoPoint | null;
  outbox_pending: number;
  pitch_rad?: number | null;
  /**
   * downward range finder, metres; None when out of range
   */
  range_m?: number | null;
  roll_rad?: number | null;
  /**
   * per-connection counter; gaps are link loss
   */
  seq: number;
  state: AgentState;
  ts?: string;
  type: "telemetry";
  vel_d_m_s?: number | null;
  vel_e_m_s?: number | null;
  vel_n_m_s?: number | null;
  yaw_rad?: number | null;
}
/**
 * Whether a vehicle is online, stale or offline, and how its link is doing.
 */
export interface LivePresence {
  agent_state?: AgentState | null;
  delivery_id?: number | null;
  /**
   * GCS time of the latest telemetry
   */
  last_seen_at?: string | null;
  link: LinkHealth;
  status: VehicleStatus;
  type: "presence";
  vehicle_id: number;
}
/**
 * A camera snapshot arrived; fetch the JPEG from ``url``.
 */
export interface LiveSnapshot {
  delivery_id: number | null;
  detection_box_px?: [number, number, number, number] | null;
  detection_score?: number | null;
  height: number;
  reason: "requested" | "delivery_confirmation" | "landing";
  snapshot_id: number;
  /**
   * agent time of the snapshot (UTC)
   */
  taken_at: string;
  type: "snapshot";
  /**
   * REST path of the JPEG, relative to the GCS origin
   */
  url: string;
  vehicle_id: number;
  width: number;
}
/**
 * First message on every live socket: what the GCS knows now.
 */
export interface LiveState {
  server_time: string;
  /**
   * latest telemetry per vehicle
   */
  telemetry: LiveTelemetry[];
  type: "state";
  vehicles: LivePresence[];
}
/**
 * Browser → GCS: receive only these vehicles (``None``: all vehicles).
 */
export interface LiveSubscribe {
  type: "subscribe";
  vehicle_ids?: number[] | null;
}
export interface LoginOut {
  /**
   * send as `Authorization: Bearer <token>`; the browser gets the same in a cookie
   */
  access_token: string;
  expires_at: string;
  token_type: string;
  user: UserOut;
}
export interface UserOut {
  created_at: string;
  disabled: boolean;
  full_name: string;
  id: number;
  role: Role;
  username: string;
}
export interface LoginRequest {
  password: string;
  username: string;
}
/**
 * Put a vehicle into maintenance (a reason is required) or make it available again.
 */
export interface OpsStatusUpdate {
  reason?: string;
  status: "available" | "maintenance";
}
export interface PadCreate {
  /**
   * an H marker is there: land by vision, else by position
   */
  has_marker?: boolean;
  name: string;
  position: GeoPoint;
}
export interface PadOut {
  created_at: string;
  has_marker: boolean;
  id: number;
  name: string;
  position: GeoPoint;
}
export interface PageAuditOut {
  items: AuditOut[];
  limit: number;
  offset: number;
  /**
   * matching rows in all pages
   */
  total: number;
}
export interface PageDeliverySummary {
  items: DeliverySummary[];
  limit: number;
  offset: number;
  /**
   * matching rows in all pages
   */
  total: number;
}
export interface PageParcelOut {
  items: ParcelOut[];
  limit: number;
  offset: number;
  /**
   * matching rows in all pages
   */
  total: number;
}
export interface PageUserOut {
  items: UserOut[];
  limit: number;
  offset: number;
  /**
   * matching rows in all pages
   */
  total: number;
}
export interface PageVehicleOut {
  items: VehicleOut[];
  limit: number;
  offset: number;
  /**
   * matching rows in all pages
   */
  total: number;
}
export interface PageZoneOut {
  items: ZoneOut[];
  limit: number;
  offset: number;
  /**
   * matching rows in all pages
   */
  total: number;
}
export interface ZoneOut {
  active_from: string | null;
  active_until: string | null;
  ceiling_amsl_m: number;
  created_at: string;
  floor_amsl_m: number;
  geometry: PolygonGeometry | CircleGeometry;
  id: number;
  kind: ZoneKind;
  name: string;
  reason: string;
  updated_at: string;
}
export interface PolygonGeometry {
  type: "polygon";
  /**
   * the outline's corners in order (closing the ring is optional); edges must not cross
   *
   * @minItems 3
   * @maxItems 10000
   */
  vertices: [LatLon, LatLon, LatLon, ...LatLon[]];
}
export interface ParcelCreate {
  description?: string;
  /**
   * the destination pad dispatch flies it to
   */
  destination_pad_id?: number | null;
  /**
   * metres
   */
  height_m?: number | null;
  /**
   * metres
   */
  length_m?: number | null;
  /**
   * dispatch takes higher first
   */
  priority?: number;
  recipient_address: string;
  recipient_name: string;
  recipient_phone: string;
  sender_name?: string;
  sender_phone?: string;
  /**
   * kg; must also fit the vehicle's payload
   */
  weight_kg: number;
  /**
   * metres
   */
  width_m?: number | null;
}
/**
 * Only the fields given change; allowed until the parcel is in flight.
 */
export interface ParcelUpdate {
  description?: string | null;
  destination_pad_id?: number | null;
  /**
   * metres
   */
  height_m?: number | null;
  /**
   * metres
   */
  length_m?: number | null;
  priority?: number | null;
  recipient_address?: string | null;
  recipient_name?: string | null;
  recipient_phone?: string | null;
  sender_name?: string | null;
  sender_phone?: string | null;
  weight_kg?: number | null;
  /**
   * metres
   */
  width_m?: number | null;
}
export interface PasswordChange {
  current_password: string;
  new_password: string;
}
export interface PlanOut {
  assignments: AssignmentOut[];
  unplaced: UnplacedOut[];
}
export interface UnplacedOut {
  parcel_id: number;
  tracking_code: string;
  why: string;
}
export interface PlanRequest {
  /**
   * plan only these queued parcels; all if omitted
   */
  parcel_ids?: number[] | null;
}
export interface QueuedParcelOut {
  pad: PadOut;
  parcel: ParcelOut;
}
export interface RouteCheckOut {
  /**
   * one way, horizontal
   */
  length_m: number;
  points: GeoPoint[];
  /**
   * with the vehicle given; out and back with both landings
   */
  round_trip_time_s?: number | null;
  /**
   * the vehicle's flight time after its battery reserve
   */
  usable_flight_time_s?: number | null;
}
export interface RouteIn {
  /**
   * @maxItems 1000
   */
  points: GeoPoint[];
  /**
   * also check the round trip against this vehicle's battery
   */
  vehicle_id?: number | null;
}
export interface RoutePlanIn {
  /**
   * the height the route flies at between the pads
   */
  cruise_alt_amsl_m: number;
  /**
   * when the flight leaves (zones active then count); none: now
   */
  departure?: string | null;
  destination: GeoPoint;
  start: GeoPoint;
  /**
   * time the flight (and check the battery) for this vehicle
   */
  vehicle_id?: number | null;
}
export interface SnapshotRequested {
  delivery_id: number | null;
  detail: string;
  vehicle_id: number;
}
export interface StartOut {
  command: CommandOut;
  delivery: DeliveryOut;
}
/**
 * Settings the browser UI needs; nothing secret.
 */
export interface UiConfigOut {
  alt_amsl_max_m: number;
  alt_amsl_min_m: number;
  command_timeout_s: number;
  landing_allowance_s: number;
  /**
   * credit for the map tiles (plain text)
   */
  map_attribution: string;
  /**
   * the deepest zoom the tiles exist for
   */
  map_max_native_zoom: number;
  /**
   * XYZ tile URL template; empty: draw the map without tiles
   */
  map_tile_url: string;
  max_height_above_start_m: number;
  max_parcel_weight_kg: number;
  max_route_points: number;
  min_point_spacing_m: number;
  telemetry_offline_s: number;
  telemetry_stale_s: number;
  version: string;
}
export interface UserCreate {
  full_name?: string;
  password: string;
  role: Role;
  username: string;
}
/**
 * Only the fields given change.
 */
export interface UserUpdate {
  disabled?: boolean | null;
  full_name?: string | null;
  password?: string | null;
  role?: Role | null;
}
export interface VehicleCreate {
  description?: string;
  home: GeoPoint;
  limits?: FlightLimits;
  name: string;
}
export interface VehicleRegistered {
  /**
   * the agent's token (SKYDROP_AGENT_TOKEN); shown only now, store it safely
   */
  token: string;
  vehicle: VehicleOut;
}
/**
 * Only the fields given change.
 */
export interface VehicleUpdate {
  description?: string | null;
  disabled?: boolean | null;
  home?: GeoPoint | null;
  limits?: FlightLimits | null;
  name?: string | null;
}
export interface ZoneImportOut {
  /**
   * a .plan's mission as delivery points, when it has one
   */
  route?: RouteCheckOut | null;
  /**
   * the zones stored from the file
   */
  zones: ZoneOut[];
}
/**
 * A zone or an obstacle; ``PUT`` replaces every field.
 */
export interface ZoneIn {
  /**
   * active from (ISO 8601 with zone); none: always was
   */
  active_from?: string | null;
  /**
   * active until (ISO 8601 with zone); none: for good
   */
  active_until?: string | null;
  /**
   * metres above mean sea level
   */
  ceiling_amsl_m: number;
  /**
   * metres above mean sea level
   */
  floor_amsl_m: number;
  geometry: PolygonGeometry | CircleGeometry;
  kind?: ZoneKind;
  name: string;
  reason?: string;
}

export const AgentStateValues: readonly AgentState[] = [
  "idle",
  "ready",
  "takeoff",
  "enroute",
  "approach",
  "precision_landing",
  "position_landing",
  "landed",
  "releasing",
  "return_takeoff",
  "returning",
  "home_landing",
  "completed",
  "hold",
  "emergency_landing",
  "return_home",
  "aborted",
  "failed",
];
export const AirborneStateValues: readonly AirborneState[] = [
  "takeoff",
  "enroute",
  "approach",
  "precision_landing",
  "position_landing",
  "return_takeoff",
  "returning",
  "home_landing",
  "emergency_landing",
  "return_home",
];
export const CommandActionValues: readonly CommandAction[] = [
  "start",
  "hold",
  "resume",
  "land",
  "return_home",
  "abort",
];
export const CommandStatusValues: readonly CommandStatus[] = ["pending", "succeeded", "failed", "timed_out"];
export const DeliveryStatusValues: readonly DeliveryStatus[] = [
  "planned",
  "starting",
  "in_flight",
  "returning",
  "completed",
  "returned",
  "aborted",
  "failed",
  "cancelled",
];
export const EndedDeliveryStatusValues: readonly EndedDeliveryStatus[] = [
  "completed",
  "returned",
  "aborted",
  "failed",
  "cancelled",
];
export const EventKindValues: readonly EventKind[] = [
  "state_changed",
  "preflight",
  "mission_uploaded",
  "waypoint_reached",
  "marker_detected",
  "marker_lost",
  "marker_reacquired",
  "landing_estimate",
  "landing_decision",
  "landed",
  "drop_decision",
  "parcel_released",
  "delivery_confirmed",
  "landing_result",
  "external_mode_change",
  "geofence_breach",
  "fence_updated",
  "airspace_changed",
  "obstacle_detected",
  "separation",
  "gcs_link",
  "autopilot_link",
  "warning",
  "error",
];
export const GpsFixValues: readonly GpsFix[] = ["none", "2d", "3d", "dgps", "rtk_float", "rtk_fixed"];
export const OperatorActionValues: readonly OperatorAction[] = [
  "hold",
  "resume",
  "land",
  "return_home",
  "abort",
];
export const OpsStatusValues: readonly OpsStatus[] = ["available", "in_flight", "turnaround", "maintenance"];
export const ParcelStatusValues: readonly ParcelStatus[] = [
  "registered",
  "assigned",
  "in_flight",
  "delivered",
  "returned",
  "failed",
  "cancelled",
];
export const RoleValues: readonly Role[] = ["admin", "operator", "viewer"];
export const TerminalStateValues: readonly TerminalState[] = ["completed", "aborted", "failed"];
export const VehicleStatusValues: readonly VehicleStatus[] = ["offline", "stale", "online"];
export const ZoneKindValues: readonly ZoneKind[] = ["keep_out", "keep_in", "obstacle"];
