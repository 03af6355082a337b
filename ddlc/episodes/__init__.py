"""Episode logs ``ddlc.episode/2``: the run identity (:class:`RunSpec`), the record types, the
crash-safe writer and the reader (which also reads ``ddlc.episode/1``)."""

from ddlc.episodes.log import EpisodeWriter, Located, ReadStats, read_episodes, write_episodes
from ddlc.episodes.runspec import RunSpec
from ddlc.episodes.schema import (
    SCHEMA,
    Conclusion,
    Episode,
    Event,
    LawsetRef,
    Outcome,
    PlannerInterp,
    SchemaError,
    Step,
    Task,
    WorldRef,
    lawset_ref,
    validate_json,
)
from ddlc.reason.ledger import ledger_entries, supporters

__all__ = [
    "Conclusion",
    "Episode",
    "EpisodeWriter",
    "Event",
    "LawsetRef",
    "Located",
    "Outcome",
    "PlannerInterp",
    "ReadStats",
    "RunSpec",
    "SCHEMA",
    "SchemaError",
    "Step",
    "Task",
    "lawset_ref",
    "ledger_entries",
    "supporters",
    "read_episodes",
    "validate_json",
    "write_episodes",
    "WorldRef",
]
