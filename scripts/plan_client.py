#!/usr/bin/env python3
"""Plans a site through `trowel serve` and saves the plan file.

    build/trowel serve --socket /tmp/trowel.sock &
    python3 scripts/plan_client.py --socket /tmp/trowel.sock maps/rectangle.geojson -o plan.json

Progress goes to stdout while the server plans; the plan is written as the CLI writes it
(`trowel plan -o`): the Plan message as JSON with proto field names and zeros printed, so
`trowel check SITE plan.json` accepts it. A call the server refuses prints `error: CODE: message`
on stderr, exits 1 and writes nothing; a plan that comes back incomplete (Plan.status) is written,
its issues printed, and the exit status is 4, as for `trowel plan`.

The stubs are generated at build time from proto/trowel/v1/trowel.proto into build/python;
point --stubs (or TROWEL_PY_STUBS) elsewhere for another build tree. Needs Debian's
python3-grpcio and python3-protobuf (run it with /usr/bin/python3 if another python3 comes first).
"""
import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("site", help="site GeoJSON (docs/formats.md, 'Site')")
    p.add_argument("-o", "--output", required=True, help="plan JSON to write")
    p.add_argument("--socket", default="/tmp/trowel.sock", help="server socket (unix:PATH)")
    p.add_argument("--machine", help="machine profile JSON (default: paper-reference)")
    p.add_argument("--passes", type=int, help="finishing passes (default 2)")
    p.add_argument("--overlap", type=float, help="lane overlap, fraction of the swath (default 0.5)")
    p.add_argument("--angle-deg", type=float, help="lane direction of the first pass (default: best)")
    p.add_argument("--lane-speed-mps", type=float, help="cruise speed on lanes (default: v_max)")
    p.add_argument("--no-rotation-in-place", action="store_true",
                   help="never turn on the spot: three-point turns and U-turns only")
    p.add_argument("--min-coverage", type=float,
                   help="fraction of the reachable region each pass must cover, in (0, 1] "
                        "(default 0.995); short of it the plan is incomplete (exit status 4)")
    p.add_argument("--timeout-s", type=float, default=600.0, help="deadline of the call")
    p.add_argument("--stubs", default=os.environ.get("TROWEL_PY_STUBS",
                                                      os.path.join(HERE, "..", "build", "python")),
                   help="directory holding trowel/v1/trowel_pb2*.py (default: build/python)")
    return p.parse_args()


def main():
    args = parse_args()
    sys.path.insert(0, args.stubs)
    try:
        import grpc
        from google.protobuf import json_format
    except ImportError as e:
        print(f"error: {e}: needs Debian's python3-grpcio and python3-protobuf "
              f"(run with /usr/bin/python3)", file=sys.stderr)
        return 1
    try:
        from trowel.v1 import trowel_pb2, trowel_pb2_grpc
    except ImportError as e:
        print(f"error: {e}: no stubs in {args.stubs} (build the trowel_python_stubs target, "
              f"or give --stubs / TROWEL_PY_STUBS)", file=sys.stderr)
        return 1

    request = trowel_pb2.PlanCoverageRequest()
    with open(args.site) as f:
        request.site_geojson = f.read()
    if args.machine:
        with open(args.machine) as f:
            json_format.Parse(f.read(), request.machine)
    options = request.options
    if args.passes is not None:
        options.passes.value = args.passes
    if args.overlap is not None:
        options.overlap.value = args.overlap
    if args.angle_deg is not None:
        options.sweep_angle_rad.value = args.angle_deg * math.pi / 180.0  # as `trowel plan` does
    if args.lane_speed_mps is not None:
        options.lane_speed_mps.value = args.lane_speed_mps
    if args.no_rotation_in_place:
        options.rotation_in_place.value = False
    if args.min_coverage is not None:
        options.min_coverage.value = args.min_coverage

    # Plans of large sites run to tens of MB: lift gRPC's 4 MB default on what we receive.
    channel = grpc.insecure_channel("unix:" + args.socket,
                                    options=[("grpc.max_receive_message_length", -1)])
    stub = trowel_pb2_grpc.PlanningStub(channel)
    plan = None
    try:
        for update in stub.PlanCoverage(request, timeout=args.timeout_s):
            if update.HasField("plan"):
                plan = update.plan
            else:
                print(f"{100 * update.progress.fraction:5.1f} %  {update.progress.stage}",
                      flush=True)
    except grpc.RpcError as e:
        print(f"error: {e.code().name}: {e.details()}", file=sys.stderr)
        return 1
    if plan is None:
        print("error: the server ended the call without a plan", file=sys.stderr)
        return 1

    text = json_format.MessageToJson(plan, preserving_proto_field_name=True,
                                     including_default_value_fields=True)
    temporary = args.output + ".partial"
    with open(temporary, "w") as f:
        f.write(text + "\n")
    os.replace(temporary, args.output)
    m = plan.metrics
    print(f"planned {plan.site or args.site}: {m.lane_count} lanes, {len(plan.segments)} segments, "
          f"{m.duration_s:.1f} s (ideal {m.ideal_duration_s:.1f} s, "
          f"lower bound {m.lower_bound_duration_s:.1f} s), "
          f"coverage {100 * m.coverage_ratio:.2f} %; wrote {args.output}")
    for issue in plan.issues:
        print(f"not covered: {issue.message}")
    print(f"plan {plan.status_message}")
    # As `trowel plan`: an incomplete plan is written, and said so by the exit status.
    return 0 if plan.status == trowel_pb2.Plan.complete else 4


if __name__ == "__main__":
    sys.exit(main())
