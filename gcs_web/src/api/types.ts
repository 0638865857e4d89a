/**
 * REST shapes of the GCS, named as the UI uses them. All are generated from the GCS's
 * OpenAPI document (scripts/dump_schema.py → src/generated/contracts.ts), so a renamed
 * or retyped field breaks the build instead of the screen.
 */

export type {
  CommandOut as Command,
  DeliveryDetail,
  DeliveryOut as Delivery,
  DeliverySummary,
  EventOut as DeliveryEvent,
  LoginOut,
  PageDeliverySummary,
  PageParcelOut,
  PageVehicleOut,
  ParcelOut as Parcel,
  RouteCheckOut,
  SnapshotRequested,
  StartOut,
  TrackPointOut as TrackPoint,
  UiConfigOut as UiConfig,
  UserOut as User,
  VehicleOut as Vehicle,
} from "../generated/contracts";
