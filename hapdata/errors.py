"""The one error root of hapdata and its specific subclasses.

Every error hapdata raises on purpose is a :class:`HapdataError`. Subclasses that concern a
file build their message as ``"<file>: <reason>"`` so the CLI can print it as one line.
Third-party errors are wrapped at the boundary (``raise ... from exc``).
"""

from __future__ import annotations

from pathlib import Path


class HapdataError(Exception):
    """Root of every error hapdata raises on purpose."""


class FileError(HapdataError):
    """Something is wrong with one file; the message names the file and the reason."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{path}: {reason}")

    def __reduce__(self) -> tuple[type[FileError], tuple[Path, str]]:
        # Errors cross process boundaries (executor workers): rebuild from the arguments.
        return (type(self), (self.path, self.reason))


class EpisodeFormatError(FileError):
    """A file is not a readable hapdata episode or results file."""


class NotMcapError(EpisodeFormatError):
    """The file is empty or not an MCAP file at all (no MCAP magic at its start)."""


class TruncatedFileError(EpisodeFormatError):
    """The file ends before its MCAP footer: an interrupted write or a partial copy."""


class NotAnEpisodeError(EpisodeFormatError):
    """A valid MCAP file that hapdata did not write (no hapdata metadata record)."""


class SchemaVersionError(EpisodeFormatError):
    """The file was written with a newer (or unknown) schema version than this reader knows."""


class MissingChannelError(EpisodeFormatError):
    """A channel the schema requires is absent."""


class EpisodeWriteError(FileError):
    """An episode could not be written (the target is left untouched)."""


class IngestError(FileError):
    """A source file (bag, image pair) could not be turned into an episode."""


class MapError(FileError):
    """A map file (ROS map_server YAML or its image) is missing, malformed or unreadable."""


class ProfileError(HapdataError):
    """A topic profile is malformed or does not match the bag."""


class ConfigError(HapdataError, ValueError):
    """An invalid option, recipe or configuration value.

    Also a ``ValueError``: core types refuse bad values with it, and callers that catch a
    ``ValueError`` around them keep working.
    """


class UsageError(ConfigError):
    """A bad command-line option value, or options that do not go together: the command
    exits 2, as for argparse's own usage errors, with one line naming the option."""


class ConfigFieldError(ConfigError):
    """One field of a configuration holds a bad value (:mod:`hapdata.config` raises it).

    The message is ``"[<source>: ]<owner>.<field>: <reason>"``: ``owner`` is the class
    (``SynthConfig``) or the key path in the file (``synth.people``, '' at its top level).
    """

    def __init__(self, field: str, reason: str, owner: str = "",
                 source: str | Path | None = None) -> None:
        self.field = field
        self.reason = reason
        self.owner = owner
        self.source = source
        label = f"{owner}.{field}" if owner else field
        super().__init__(f"{source}: {label}: {reason}" if source is not None
                         else f"{label}: {reason}")

    def __reduce__(self) -> tuple[type[ConfigFieldError],
                                  tuple[str, str, str, str | Path | None]]:
        return (type(self), (self.field, self.reason, self.owner, self.source))


class StdoutError(HapdataError):
    """The command's report could not be written to stdout (a full disk, a closed
    descriptor): one line on stderr, exit 1."""


class CheckpointError(FileError):
    """A model checkpoint is corrupt, foreign, or carries pickled code."""


class PlanError(FileError):
    """An episode could not be planned on (unreadable, or its cost cannot be built)."""


class TrainingDivergedError(HapdataError):
    """The training loss became NaN or infinite."""


class MissingDependencyError(HapdataError):
    """An optional dependency (an extra) is needed for the requested feature."""

    def __init__(self, package: str, extra: str, feature: str) -> None:
        self.package = package
        self.extra = extra
        self.feature = feature
        super().__init__(
            f"{feature} needs the optional package '{package}': "
            f"pip install 'hapdata[{extra}]'"
        )

    def __reduce__(self) -> tuple[type[MissingDependencyError], tuple[str, str, str]]:
        return (type(self), (self.package, self.extra, self.feature))

