#!/usr/bin/env python3
"""Submit a sweep to an mcsweep coordinator, wait for it, and print its results: from Python.

The whole protocol is proto/mcsweep.proto: one serialized Envelope per ZeroMQ frame, a DEALER
socket to the coordinator's ROUTER, one reply per request. Needs pyzmq and protobuf (Debian:
python3-zmq python3-protobuf) and the module generated from the .proto:

    protoc --python_out=DIR -I proto proto/mcsweep.proto

usage: PYTHONPATH=DIR submit_and_query.py ENDPOINT SWEEP.yaml [TIMEOUT_SECONDS]
"""
import json
import sys
import time

import zmq

import mcsweep_pb2 as pb


def request(socket, envelope, timeout_ms=5000):
    """Sends one request and returns the reply; exits on an error reply or no answer."""
    envelope.version = pb.VERSION_CURRENT
    socket.send(envelope.SerializeToString())
    if not socket.poll(timeout_ms):
        sys.exit(f"the coordinator did not answer within {timeout_ms / 1000} s")
    reply = pb.Envelope()
    reply.ParseFromString(socket.recv())
    if reply.HasField("error"):
        sys.exit(f"coordinator: {reply.error.message}")
    return reply


def main():
    endpoint, spec_path = sys.argv[1], sys.argv[2]
    timeout = float(sys.argv[3]) if len(sys.argv) > 3 else 600
    socket = zmq.Context.instance().socket(zmq.DEALER)
    socket.setsockopt(zmq.LINGER, 0)
    socket.connect(endpoint)

    submit = pb.Envelope()
    submit.submit.spec_yaml = open(spec_path).read()
    submit.submit.file_name = spec_path
    sweep_id = request(socket, submit).submit_reply.sweep_id
    print(f"sweep {sweep_id} submitted")

    deadline = time.time() + timeout
    while True:
        query = pb.Envelope()
        query.status_query.sweep_id = sweep_id
        s = request(socket, query).status_reply.sweeps[0]
        print(f"  {s.done} done, {s.running} running, {s.queued} queued, "
              f"{s.episodes_stored}/{s.episodes_total} episodes")
        if s.queued == 0 and s.running == 0:
            break
        if time.time() > deadline:
            sys.exit("timed out waiting for the sweep")
        time.sleep(0.5)

    query = pb.Envelope()
    query.results_query.sweep_id = sweep_id
    for job in request(socket, query).results_reply.jobs:
        params = json.loads(job.params_json)
        print(f"job {job.job_id} alpha={params.get('alpha')} seed={job.seed} {job.status} "
              f"episodes={job.episodes} final_ma100={job.final_moving_average:.1f}")


if __name__ == "__main__":
    main()
