/**
 * REST shapes of the GCS, named as the UI uses them. All are generated from the GCS's
 * OpenAPI document (scripts/dump_schema.py → src/generated/contracts.ts), so a renamed
 * or retyped field breaks the build instead of the screen.
 */

export type {
  ApplyOut as DispatchApplied,
  AssignmentOut as Assignment,
  CommandOut as Command,
  DeliveryDetail,
  DeliveryOut as Delivery,
  DeliverySummary,
  EventOut as DeliveryEvent,
  LoginOut,
  PadOut as Pad,
  PageDeliverySummary,
  PageParcelOut,
  PageVehicleOut,
  ParcelOut as Parcel,
  PlanOut as DispatchPlan,
  QueuedParcelOut as QueuedParcel,
  RouteCheckOut,
  SnapshotRequested,
  StartOut,
  TrackPointOut as TrackPoint,
  UiConfigOut as UiConfig,
  UnplacedOut as Unplaced,
  UserOut as User,
  VehicleOut as Vehicle,
} from "../generated/contracts";
