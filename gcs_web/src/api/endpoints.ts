/** Every REST path the UI calls, in one place (gcs_server/api/routes). */

import type {
  ApplyRequest,
  DeliveryCreate,
  FleetVehicle,
  GeoPoint,
  OperatorAction,
  OpsStatusUpdate,
  PadCreate,
  PageZoneOut,
  ParcelUpdate,
  RoutePlanIn,
  ZoneImportOut,
  ZoneIn,
  ZoneOut,
} from "../generated/contracts";
import type { Api, Query } from "./client";
import type {
  Command,
  Delivery,
  DeliveryDetail,
  DispatchApplied,
  DispatchPlan,
  LoginOut,
  Pad,
  PageDeliverySummary,
  PageParcelOut,
  PageVehicleOut,
  Parcel,
  QueuedParcel,
  RouteCheckOut,
  SnapshotRequested,
  StartOut,
  UiConfig,
  User,
  Vehicle,
} from "./types";

export const endpoints = {
  login: (api: Api, username: string, password: string) =>
    api.post<LoginOut>("/api/auth/login", { username, password }),
  logout: (api: Api) => api.post<void>("/api/auth/logout"),
  me: (api: Api) => api.get<User>("/api/auth/me"),
  config: (api: Api) => api.get<UiConfig>("/api/config"),

  parcels: (api: Api, query: Query) => api.get<PageParcelOut>("/api/parcels", query),
  createParcel: (api: Api, body: Record<string, unknown>) => api.post<Parcel>("/api/parcels", body),
  /** Only the fields given change; refused (409) once the parcel is in the air or finished. */
  updateParcel: (api: Api, id: number, body: ParcelUpdate) => api.request<Parcel>("PATCH", `/api/parcels/${id}`, body),
  cancelParcel: (api: Api, id: number) => api.post<Parcel>(`/api/parcels/${id}/cancel`),

  vehicles: (api: Api) => api.get<PageVehicleOut>("/api/vehicles", { limit: 500 }),
  /** Every vehicle with its operational status, battery and current delivery (with its progress). */
  fleet: (api: Api) => api.get<FleetVehicle[]>("/api/fleet"),
  /** Admin only: into maintenance (a reason is required) or back to available. */
  setOpsStatus: (api: Api, vehicleId: number, body: OpsStatusUpdate) =>
    api.request<Vehicle>("PUT", `/api/vehicles/${vehicleId}/ops-status`, body),

  deliveries: (api: Api, query: Query) => api.get<PageDeliverySummary>("/api/deliveries", query),
  delivery: (api: Api, id: number) => api.get<DeliveryDetail>(`/api/deliveries/${id}`),
  createDelivery: (api: Api, body: DeliveryCreate) => api.post<Delivery>("/api/deliveries", body),
  cancelDelivery: (api: Api, id: number) => api.post<Delivery>(`/api/deliveries/${id}/cancel`),
  startDelivery: (api: Api, id: number) => api.post<StartOut>(`/api/deliveries/${id}/start`),
  command: (api: Api, id: number, action: OperatorAction) =>
    api.post<Command>(`/api/deliveries/${id}/commands`, { action }),
  /** Delivery points of a QGroundControl .plan or GeoJSON file, read and shape-checked by the GCS. */
  importRoute: (api: Api, kind: "plan" | "geojson", document: unknown) =>
    api.post<RouteCheckOut>(`/api/routes/import/${kind}`, document),
  /** Validate points against the limits and the zones active now; a 422 lists the legs that meet one. */
  checkRoute: (api: Api, points: GeoPoint[], vehicleId: number | null) =>
    api.post<RouteCheckOut>("/api/routes/check", { points, vehicle_id: vehicleId }),
  planRoute: (api: Api, body: RoutePlanIn) => api.post<RouteCheckOut>("/api/routes/plan", body),

  zones: (api: Api) => api.get<PageZoneOut>("/api/zones", { limit: 500 }),
  createZone: (api: Api, body: ZoneIn) => api.post<ZoneOut>("/api/zones", body),
  /** Replace every field of a stored zone (operators and admins). */
  updateZone: (api: Api, id: number, body: ZoneIn) => api.request<ZoneOut>("PUT", `/api/zones/${id}`, body),
  deleteZone: (api: Api, id: number) => api.request<void>("DELETE", `/api/zones/${id}`),
  /** A QGroundControl .plan's fence stored as zones; its mission, if any, comes back as points. */
  importFence: (api: Api, document: unknown) => api.post<ZoneImportOut>("/api/zones/import/plan", document),
  fencePlan: "/api/zones/export/plan",

  /** Registered destination pads, by name; operators and admins add them. */
  pads: (api: Api) => api.get<Pad[]>("/api/pads"),
  createPad: (api: Api, body: PadCreate) => api.post<Pad>("/api/pads", body),
  /** Registered parcels with a pad, waiting for a vehicle: by priority, then age. */
  dispatchQueue: (api: Api) => api.get<QueuedParcel[]>("/api/dispatch/queue"),
  /** A proposal for every queued parcel (nothing created). Operators and admins. */
  planDispatch: (api: Api) => api.post<DispatchPlan>("/api/dispatch/plan", {}),
  /** Creates the planned deliveries of the assignments given: all of them, or none (409/422). */
  applyDispatch: (api: Api, body: ApplyRequest) => api.post<DispatchApplied>("/api/dispatch/apply", body),

  requestSnapshot: (api: Api, vehicleId: number) => api.post<SnapshotRequested>(`/api/vehicles/${vehicleId}/snapshot`),

  /** Download links (the browser follows them with the session cookie). */
  exports: (id: number) => ({
    trackCsv: `/api/deliveries/${id}/track.csv`,
    trackGeojson: `/api/deliveries/${id}/track.geojson`,
    routePlan: `/api/deliveries/${id}/route.plan`,
    routeGeojson: `/api/deliveries/${id}/route.geojson`,
    snapshot: `/api/deliveries/${id}/snapshot.jpg`,
  }),
};
