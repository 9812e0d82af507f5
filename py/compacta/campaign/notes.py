"""Why runs are left: the reasons that `compacta campaign note` records against runs of a campaign directory.

    compacta campaign note study/ --beds 40k --reason "estimated 10 h of CPU on the uniform path; next session"
    compacta campaign note study/ --beds 40k --clear

DIR/notes.json holds {run name: {reason, time}}. Status and the report show a run's note for as long as the
run is not done; a note changes nothing that `campaign run` does. A note belongs to the run's identity (its
name carries the compaction hash): after a change of settings or versions makes new runs of the same rows,
their old notes are no longer shown, and `--clear` with no selection removes every note, those too. The
command may run while a client computes the campaign: the client never writes this file, and a lock beside it
keeps two note commands from losing each other's change. A notes file that cannot be read makes status and
the report warn and go on without notes (`read`), so that it cannot cost the report of a long campaign.
"""
from __future__ import annotations

import contextlib
import fcntl
import json
import time

from .store import CampaignDirectory, write_json
from .table import CampaignError, selects

NOTES_FORMAT = "compacta-campaign-notes"
NOTES_VERSION = 1


class RunNotes:
    def __init__(self, directory):
        self.directory = directory if isinstance(directory, CampaignDirectory) else CampaignDirectory(directory)
        self.path = self.directory.root / "notes.json"

    def load(self) -> dict:
        """{run name: {reason, time}}; {} without notes. CampaignError for a file that is not a notes file."""
        try:
            data = json.loads(self.path.read_text())
        except FileNotFoundError:
            return {}
        except (OSError, ValueError) as err:
            raise CampaignError(f"{self.path}: unreadable ({err}); remove it to drop the notes") from None
        if not isinstance(data, dict) or data.get("format") != NOTES_FORMAT \
                or data.get("format_version") != NOTES_VERSION or not isinstance(data.get("runs"), dict):
            raise CampaignError(f"{self.path}: not a version-{NOTES_VERSION} campaign notes file")
        return data["runs"]

    def read(self) -> tuple:
        """(notes, warnings): the notes, or {} and the reason when the file cannot be read."""
        try:
            return self.load(), []
        except CampaignError as err:
            return {}, [f"notes not shown: {err}"]

    def set(self, names, reason: str | None) -> None:
        """Record `reason` against each run of `names` (None: every run with a note); a reason of None clears
        their notes."""
        with self._locked():
            notes = self.load()
            for name in list(notes) if names is None else names:
                if reason is None:
                    notes.pop(name, None)
                else:
                    notes[name] = {"reason": reason, "time": time.time()}
            write_json(self.path, {"format": NOTES_FORMAT, "format_version": NOTES_VERSION, "runs": notes})

    @contextlib.contextmanager
    def _locked(self):
        with open(self.directory.root / ".notes.lock", "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)


def select(plan: dict, beds=None, m=None, seeds=None) -> list:
    """Names of the planned runs on these beds, at these exponents and seeds (None: any); CampaignError when
    none matches, so that a mistyped selection is not a silent no-op."""
    names = [run["name"] for run in plan["runs"]
             if selects(run["spec"]["bed"]["name"], run["spec"]["law"]["m"], run["spec"]["bed"]["seed"],
                        beds=beds, exponents=m, seeds=seeds)]
    if not names:
        asked = "; ".join(f"{label} {', '.join(str(v) for v in values)}"
                          for label, values in (("beds", beds), ("m", m), ("seeds", seeds)) if values)
        raise CampaignError(f"no run of campaign {plan.get('name')!r} matches {asked or 'the selection'}")
    return names
