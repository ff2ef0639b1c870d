"""Run a campaign of slow fake trials (for the SIGKILL test): python campaign_driver.py OUT MARKERS N SLEEP."""

import sys
from pathlib import Path

from capermoma_bt.experiments.campaign import run_campaign
from capermoma_bt.experiments.results import TrialSpec


def specs(markers: str, n: int, sleep_s: float) -> list[TrialSpec]:
    return [
        TrialSpec(
            campaign="killtest",
            trial_id=f"t{i:02d}",
            tree="trees/capermoma.xml",
            world="scenario1",
            pose=i % 5,
            object_label="apple",
            seed=100 + i,
            options={"marker_dir": markers, "sleep_s": sleep_s + 0.4 * (i % 2)},
        )
        for i in range(n)
    ]  # staggered, so that two trials never finish at the same moment as the kill


if __name__ == "__main__":
    out, markers, n, sleep_s, resume = (
        sys.argv[1],
        sys.argv[2],
        int(sys.argv[3]),
        float(sys.argv[4]),
        sys.argv[5] == "1",
    )
    summary = run_campaign(
        specs(markers, n, sleep_s),
        "capermoma_fake_trial:run_trial_spec",
        Path(out),
        workers=2,
        resume=resume,
        progress=False,
    )
    print(f"ran={summary.ran} skipped={summary.skipped}")
