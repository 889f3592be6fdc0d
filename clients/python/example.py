#!/usr/bin/env python3
"""Submit a suite to a daemon of the lab, wait for it, and load every
sample of it into pandas from its Parquet table.

    PYTHONPATH=clients/python python clients/python/example.py http://127.0.0.1:8080 [TOKEN]

Needs the client's dependencies (httpx, attrs, python-dateutil) and pandas
with pyarrow. Exits non-zero when the suite did not pass.
"""
import io
import sys
import time

import pandas as pd

from ankle_hil_client import AuthenticatedClient, Client
from ankle_hil_client.api.lab import create_suite, get_suite
from ankle_hil_client.api.lab import get_suite_parquet
from ankle_hil_client.models import SuiteRequest


def main(base_url: str, token: str | None = None) -> int:
    # The operations' paths start with /api/v1.
    base_url = base_url.rstrip("/")
    client = AuthenticatedClient(base_url=base_url, token=token) if token else Client(base_url=base_url)
    request = SuiteRequest.from_dict(
        {
            "name": "python-example",
            "runs": [
                {
                    "name": "sine-20deg",
                    "request": {
                        "profile": "multi-pma-4",
                        "trajectory": {"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": 1},
                    },
                },
                {
                    "name": "step-10deg",
                    "request": {
                        "profile": "multi-pma-4",
                        "trajectory": {"kind": "step", "from_deg": 0, "to_deg": 10, "at_s": 0.2, "duration_s": 1},
                    },
                },
            ],
        }
    )
    created = create_suite.sync(client=client, body=request)
    if created is None or not hasattr(created, "id"):
        print(f"the suite was refused: {created}", file=sys.stderr)
        return 2
    deadline = time.monotonic() + 120
    while True:
        suite = get_suite.sync(id=created.id, client=client)
        if suite.state == "finished":
            break
        if time.monotonic() > deadline:
            print(f"suite {created.id} did not finish in time", file=sys.stderr)
            return 2
        time.sleep(0.2)
    table = get_suite_parquet.sync_detailed(id=created.id, client=client)
    samples = pd.read_parquet(io.BytesIO(table.content))
    by_entry = samples.groupby("entry").agg(
        samples=("sample_seq", "size"),
        rmse_deg=("error_deg", lambda e: float((e**2).mean() ** 0.5)),
    )
    print(f"suite {created.id} {suite.verdict}: {len(samples)} samples")
    print(by_entry.to_string())
    expected = {e.name for e in suite.runs}
    if set(by_entry.index) != expected:
        print(f"entries in the table {sorted(by_entry.index)} != the suite's {sorted(expected)}", file=sys.stderr)
        return 1
    return 0 if suite.verdict == "passed" else 1


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
