import { describe, expect, it } from "vitest";
import { parseErrorBody } from "../src/lib/apiErrors";

describe("API error bodies", () => {
  it("maps FastAPI 422 details to their fields", () => {
    const e = parseErrorBody(422, {
      detail: [
        { type: "greater_than", loc: ["body", "weight_kg"], msg: "Input should be greater than 0" },
        { type: "value_error", loc: ["body", "recipient_phone"], msg: "Value error, not a phone number" },
        { type: "missing", loc: ["body", "points", 2, "alt_amsl"], msg: "Field required" },
        { type: "json_invalid", loc: ["body"], msg: "JSON decode error" },
      ],
    });
    expect(e.fields).toEqual({
      weight_kg: ["Input should be greater than 0"],
      recipient_phone: ["not a phone number"],
      "points.2.alt_amsl": ["Field required"],
    });
    expect(e.form).toEqual(["JSON decode error"]);
  });

  it("reads the GCS's detail + errors shape", () => {
    const e = parseErrorBody(422, {
      detail: "weight_kg: Input should be greater than 0 (and 1 more)",
      errors: [
        { loc: ["body", "weight_kg"], msg: "Input should be greater than 0", type: "greater_than" },
        { loc: ["body", "recipient_name"], msg: "Field required", type: "missing" },
      ],
    });
    expect(e.fields).toEqual({ weight_kg: ["Input should be greater than 0"], recipient_name: ["Field required"] });
    expect(e.form).toEqual([]);
  });

  it("ties a route rule error to its delivery point", () => {
    const e = parseErrorBody(422, { detail: "point 2 (waypoint) repeats the point before it", point_index: 1 });
    expect(e.fields).toEqual({ "points.1": ["point 2 (waypoint) repeats the point before it"] });
  });

  it("falls back to one form message", () => {
    expect(parseErrorBody(409, { detail: "the delivery is already started" }).form).toEqual([
      "the delivery is already started",
    ]);
    expect(parseErrorBody(502, "<html>").form).toEqual(["server error (502)"]);
    expect(parseErrorBody(404, null).form).toEqual(["request refused (404)"]);
  });
});
