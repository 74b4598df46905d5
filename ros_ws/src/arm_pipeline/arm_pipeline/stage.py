"""The stage protocol: one input sample's bytes in, the stage's messages' bytes out (no rclpy).

A stage is an object with a fixed input topic and output topics. The live node
(:mod:`arm_pipeline.node`) and the batch path (``arm process``) hand it the same serialized
input messages in the same order and write what it returns, so a live bag and a batch bag hold
the same bytes. :class:`SampleStage` is the base every stage derives from; it owns what every
stage does the same way:

- read each input message's stamp (:meth:`SampleStage.stamp_of`), check the sample time and
  count the drops (:class:`DropCounter`), then decode the input with the topic's codec
  (:meth:`SampleStage.decode`), :meth:`SampleStage.compute`, and serialize the outputs
  canonically;
- the counters (:class:`StageStats`);
- periodic diagnostics in sample time (:class:`~arm_pipeline.decimation.Decimator`) and the
  progress/summary values;
- the error report of a sample it cannot process.

A stage's parameters are a dataclass (``Config``, derived from :class:`StageConfig`) whose
fields become the node's ROS parameters, with the same names, types and defaults.

**Stamps before values.** The base handles a message by its stamp first, read from the header
without decoding the rest; it decodes a sample only to compute it. A stage that computes only
some samples (the impedance's frozen instants) says which in :meth:`SampleStage.due`: the
others are counted, and their bytes never decoded (but the first sample's, so that a broken
contract shows at once). :meth:`~SampleStage.decode` therefore always decodes, and a stage
never has to return bytes from it to stay cheap.

**Paired inputs.** A stage may read, besides its input topic, ``paired_inputs``: topics with
one message per sample *at the same stamps* (the outputs of earlier stages, e.g. the joint
kinematics and the activations of one sample). :meth:`SampleStage.offer` takes the messages of
all of them in any interleaving (each topic in stamp order, as its publisher sends it), joins
them by :meth:`~SampleStage.stamp_of` and computes a sample as soon as every one of its parts
has arrived, so the live node (which sees them in arrival order) and the batch path (which
feeds them in production order) compute the same samples in the same order. A part that can
never be completed (its stamp is older than a completed sample: a topic lost that sample) is
discarded and counted (``samples_unpaired``).

**Optional inputs.** ``optional_inputs`` are paired inputs a configuration may leave out (the
airframe's acceleration, which only some logs have): a node subscribes to them always, and
:meth:`SampleStage.required_inputs` says which ones complete a sample. The messages of an
optional input that is not required are counted and left alone (``messages_ignored``).
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Mapping
from functools import cache
from typing import Any, ClassVar

from arm_rostools import cdr
from arm_rostools.msgtypes import message_class

from . import diagnostics as diag
from . import topics
from .codecs import wire
from .decimation import Decimator
from .errors import MessageContractError, PipelineError, SampleTimeError, StageConfigError
from .topics import DIAGNOSTICS, TopicContract

#: What :meth:`SampleStage.process` returns: ``(topic, serialized message)`` pairs, in order.
Outputs = list[tuple[str, bytes]]


@dataclasses.dataclass(frozen=True)
class StageConfig:
    """Parameters every stage has.

    Attributes:
        sample_rate: Input sample rate [Hz] the drop count compares stamps against (0: the
            period between the first two samples).
        diagnostics_period: Sample-time period of the periodic diagnostics [s].
    """

    sample_rate: float = 0.0
    diagnostics_period: float = 1.0


def config_from_parameters(config_type: type, values: Mapping[str, Any]):
    """A ``config_type`` instance from name/value pairs (unknown names and wrong types are a
    :class:`StageConfigError`); missing names keep their defaults."""
    fields = {f.name: f for f in dataclasses.fields(config_type)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise StageConfigError(f"unknown parameter(s) {', '.join(unknown)} "
                               f"(known: {', '.join(fields)})")
    kwargs = {}
    for name, value in values.items():
        default = fields[name].default
        kind = type(default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is tuple and not isinstance(value, (str, bytes, bool)) \
                and hasattr(value, "__len__"):
            # a ROS array parameter arrives as a list or an array.array; an array field must
            # keep its length and its element type
            items = list(value)
            element = type(default[0]) if default else float
            if element is float:
                items = [float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                         for v in items]
            if len(items) != len(default) or not all(
                    isinstance(v, element) and not isinstance(v, bool) for v in items):
                raise StageConfigError(f"parameter '{name}': {value!r} is not {len(default)} "
                                       f"{element.__name__} values")
            value = tuple(items)
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise StageConfigError(f"parameter '{name}': {value!r} is not a {kind.__name__}")
        kwargs[name] = value
    return config_type(**kwargs)


@dataclasses.dataclass
class StageStats:
    """Counters since the start: samples received, processed, and missing from the input."""

    received: int = 0
    processed: int = 0
    drops: int = 0


class DropCounter:
    """Counts samples missing from a stream of stamps and rejects non-increasing time.

    Args:
        sample_rate: Expected rate [Hz]; 0 takes the period between the first two stamps.
    """

    def __init__(self, sample_rate: float = 0.0) -> None:
        self._period_ns: int | None = int(round(1e9 / sample_rate)) if sample_rate > 0 else None
        self.last_ns: int | None = None
        self.drops = 0

    def observe(self, stamp_ns: int) -> None:
        """Account for one stamp [ns]; raises SampleTimeError if time does not increase."""
        if self.last_ns is not None:
            gap = stamp_ns - self.last_ns
            if gap <= 0:
                raise SampleTimeError(f"sample time not increasing at {stamp_ns * 1e-9:.6f} s")
            if self._period_ns is None:
                self._period_ns = gap
            elif gap > 1.5 * self._period_ns:
                self.drops += int(round(gap / self._period_ns)) - 1
        self.last_ns = stamp_ns


class SampleStage(ABC):
    """Base of every pipeline stage: stamp -> decode -> compute -> encode, with counters and
    reports.

    Subclasses set the class attributes and implement :meth:`decode` and :meth:`compute`;
    they may restrict :meth:`due`, and extend :meth:`values` and :meth:`status` for their
    diagnostics.

    Class attributes:
        name: Node name (also the prefix of log lines), e.g. ``"arm_ik"``.
        diagnostic_name: ``DiagnosticStatus.name`` of its reports.
        input_topic: The topic whose samples it processes.
        paired_inputs: Topics whose messages of the same stamp complete a sample (module
            docstring; :meth:`decode_paired` decodes them); none by default.
        optional_inputs: Paired inputs a configuration may leave out
            (:meth:`required_optional`); none by default.
        output_topics: The topics it may publish (each a pipeline contract).
        Config: Its parameter dataclass (a :class:`StageConfig`).
        errors: Exception types meaning "this sample cannot be processed" besides
            :class:`~arm_pipeline.errors.PipelineError` (e.g. model errors).
        contracts: Contracts of topics that are not pipeline topics (a stage under test, a
            plug-in's private output); the pipeline's own live in :mod:`arm_pipeline.topics`
            and cannot be redefined here.
    """

    name: ClassVar[str]
    diagnostic_name: ClassVar[str]
    input_topic: ClassVar[str]
    paired_inputs: ClassVar[tuple[str, ...]] = ()
    optional_inputs: ClassVar[tuple[str, ...]] = ()
    output_topics: ClassVar[tuple[str, ...]]
    Config: ClassVar[type] = StageConfig
    errors: ClassVar[tuple[type[BaseException], ...]] = ()
    contracts: ClassVar[tuple[TopicContract, ...]] = ()

    def __init__(self, config: StageConfig) -> None:
        for topic in (*self.input_topics(), *self.output_topics):
            self.contract_of(topic)  # every topic a stage touches has a contract
        self.config = config
        self.stats = StageStats()
        self.hardware_id = self.name
        if type(self).stamp_of is SampleStage.stamp_of:
            for topic in self.input_topics():
                type_name = self.contract_of(topic).type_name
                if not _starts_with_header(type_name):
                    raise StageConfigError(f"stage '{self.name}': {topic} carries {type_name}, "
                                           "which has no std_msgs/Header to read the stamp "
                                           "from; the stage must define stamp_of")
        self._inputs = (self.input_topic, *self.paired_inputs,
                        *(t for t in self.optional_inputs if t in self.required_optional()))
        #: Messages of an optional input this configuration does not use.
        self.ignored = 0
        self._drops = DropCounter(config.sample_rate)
        self._diagnostics = Decimator(int(round(config.diagnostics_period * 1e9)))
        self._current_ns = 0
        #: Parts of samples waiting for the others: stamp -> {topic: serialized message}.
        self._pending: dict[int, dict[str, bytes]] = {}
        self.unpaired = 0

    @classmethod
    def from_parameters(cls, **values: Any) -> SampleStage:
        """The stage built from parameter values (names and types of ``Config``)."""
        return cls(config_from_parameters(cls.Config, values))

    @classmethod
    def contract_of(cls, topic: str) -> TopicContract:
        """The contract of a topic this stage reads or writes."""
        own = {c.name: c for c in cls.contracts}
        if topic in own:
            if topic in topics.CONTRACTS:
                raise StageConfigError(f"stage '{cls.name}' redefines the contract of the "
                                       f"pipeline topic {topic}")
            return own[topic]
        return topics.contract(topic)

    @classmethod
    def input_topics(cls) -> tuple[str, ...]:
        """Every topic a node of the stage subscribes to: the input topic, the paired inputs,
        then the optional ones."""
        return (cls.input_topic, *cls.paired_inputs, *cls.optional_inputs)

    def required_optional(self) -> tuple[str, ...]:
        """The optional inputs this configuration uses (default: none)."""
        return ()

    def required_inputs(self) -> tuple[str, ...]:
        """The topics whose messages of one stamp complete a sample."""
        return self._inputs

    @classmethod
    def sample_errors(cls) -> tuple[type[BaseException], ...]:
        """Everything :meth:`process` raises for a sample it cannot process."""
        return (PipelineError, *cls.errors)

    # -- the per-sample path -----------------------------------------------------------------
    def stamp_of(self, topic: str, data: bytes) -> int:
        """The stamp [ns] of a serialized message of one of :meth:`input_topics`.

        The base pairs, orders and schedules samples by it before anything is decoded.
        Default: the std_msgs/Header stamp read in place (:func:`.codecs.wire.header_stamp`);
        a message that is not plain little-endian CDR is decoded for it. A stage reading a
        type without a leading header defines its own (the base refuses it otherwise)."""
        stamp_ns = wire.header_stamp(data)
        if stamp_ns is None:
            stamp_ns = self._decode(topic, data)[0]
        return stamp_ns

    def due(self, stamp_ns: int) -> bool:
        """Whether the sample at ``stamp_ns`` is computed; called once per sample, in stamp
        order, after its time was checked. A sample that is not due is counted (received,
        processed, drops, the periodic diagnostics) but neither computed nor decoded, except
        the first one: it is decoded so that a broken contract shows at once. Default: every
        sample."""
        return True

    @abstractmethod
    def decode(self, data: bytes) -> tuple[int, Any]:
        """``(stamp_ns, sample)`` of one serialized input message (raise
        MessageContractError for one that breaks the input topic's contract); the stamp is
        :meth:`stamp_of`'s (a message whose decoded stamp differs breaks the contract)."""

    @abstractmethod
    def compute(self, stamp_ns: int, sample: Any) -> list[tuple[str, Any]]:
        """The ``(topic, message)`` outputs of one sample, in publishing order; a message may
        be given as its canonical CDR bytes already (the codecs' fast encoders)."""

    def prepare(self, topic: str, payloads: list[bytes]) -> None:  # noqa: B027 (a hook)
        """A hint from the batch path: ``payloads`` are the next messages of ``topic`` the
        stage will be offered, in order. A stage may solve them ahead in one compiled call, as
        long as :meth:`compute` then returns exactly what it would have computed sample by
        sample (the live node never calls this). Default: nothing."""

    def decode_paired(self, topic: str, data: bytes) -> tuple[int, Any]:
        """``(stamp_ns, value)`` of a message of the paired input ``topic`` (stages with
        paired inputs implement it; raise MessageContractError for a broken contract)."""
        raise NotImplementedError(f"stage '{self.name}' declares paired inputs but does not "
                                  "decode them")

    def process(self, data: bytes) -> Outputs:
        """:meth:`offer` of a message of the input topic (the whole sample of a stage without
        paired inputs)."""
        return self.offer(self.input_topic, data)

    def offer(self, topic: str, data: bytes) -> Outputs:
        """One serialized message of any of :meth:`input_topics`; the outputs of the sample it
        completes, periodic diagnostics appended (none while the sample's other parts are
        missing). For a stage with paired inputs, :meth:`compute` gets ``(input sample,
        {paired topic: value})``.

        Raises:
            One of :meth:`sample_errors`: nothing of that sample is returned;
            :meth:`error_report` gives the diagnostics to publish. Also for a message of a
            topic the stage does not read, or a second message of one topic at one stamp.
        """
        if topic not in self._inputs:
            if topic in self.optional_inputs:
                self.ignored += 1  # this configuration does not use it
                return []
            raise MessageContractError(f"stage '{self.name}' does not read {topic}")
        if topic == self.input_topic:
            self.stats.received += 1
        stamp_ns = self.stamp_of(topic, data)
        if len(self._inputs) == 1:
            return self._complete(stamp_ns, {topic: data})
        parts = self._pair(topic, stamp_ns, data)
        return [] if parts is None else self._complete(stamp_ns, parts)

    @property
    def pending(self) -> int:
        """Samples of which some parts arrived and others not yet."""
        return len(self._pending)

    def _pair(self, topic: str, stamp_ns: int, data: bytes) -> dict[str, bytes] | None:
        """Every part of the sample at ``stamp_ns`` once ``data`` completes it, else None."""
        parts = self._pending.setdefault(stamp_ns, {})
        if topic in parts:
            raise MessageContractError(f"{topic}: a second message at "
                                       f"{stamp_ns * 1e-9:.6f} s")
        parts[topic] = data
        if len(parts) < len(self._inputs):
            return None
        del self._pending[stamp_ns]
        # every topic arrives in stamp order, so a part older than this sample stays alone
        stale = [t for t in self._pending if t < stamp_ns]
        for t in stale:
            del self._pending[t]
        self.unpaired += len(stale)
        return parts

    def _complete(self, stamp_ns: int, parts: dict[str, bytes]) -> Outputs:
        """Check the sample's time, decode and compute it if it is due, count it."""
        self._current_ns = stamp_ns
        self._drops.observe(stamp_ns)
        self.stats.drops = self._drops.drops
        outputs: Outputs = []
        if self.due(stamp_ns):
            outputs = [(topic, msg if isinstance(msg, bytes) else cdr.serialize(msg))
                       for topic, msg in self.compute(stamp_ns, self._sample(stamp_ns, parts))]
        elif not self.stats.processed:
            self._sample(stamp_ns, parts)  # the first sample's contract, not the first due one's
        self.stats.processed += 1
        if self._diagnostics.take(stamp_ns):
            outputs.append((DIAGNOSTICS, self.report()))
        return outputs

    def _sample(self, stamp_ns: int, parts: dict[str, bytes]) -> Any:
        """What :meth:`compute` gets: the decoded input, with the decoded paired parts."""
        primary = self._decoded(self.input_topic, parts[self.input_topic], stamp_ns)
        if len(self._inputs) == 1:
            return primary
        return primary, {t: self._decoded(t, parts[t], stamp_ns) for t in self._inputs[1:]}

    def _decoded(self, topic: str, data: bytes, stamp_ns: int) -> Any:
        decoded_ns, value = self._decode(topic, data)
        if decoded_ns != stamp_ns:
            raise MessageContractError(f"{topic}: the message decodes to the stamp "
                                       f"{decoded_ns} ns, its header says {stamp_ns} ns")
        return value

    def _decode(self, topic: str, data: bytes) -> tuple[int, Any]:
        if topic == self.input_topic:
            return self.decode(data)
        return self.decode_paired(topic, data)

    # -- reports -----------------------------------------------------------------------------
    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the last sample whose time was checked: computed, or counted only (not
        :meth:`due`), or failed afterwards (None before the first)."""
        return self._drops.last_ns

    def values(self) -> dict[str, object]:
        """Key/value pairs of the diagnostics (extend with the stage's own)."""
        out: dict[str, object] = {"samples_received": self.stats.received,
                                  "samples_processed": self.stats.processed,
                                  "samples_dropped": self.stats.drops}
        if len(self._inputs) > 1:
            out["samples_unpaired"] = self.unpaired
        if self.ignored:
            out["messages_ignored"] = self.ignored
        return out

    def status(self) -> tuple[str, str]:
        """``(level, message)`` of a periodic report."""
        if self.stats.drops:
            return "WARN", f"{self.stats.drops} input samples missing"
        if self.unpaired:
            return "WARN", (f"{self.unpaired} samples missing a part on "
                            f"{', '.join(self._inputs)}")
        return "OK", "running"

    def report(self) -> bytes:
        """Serialized diagnostics at the last sample's time."""
        level, message = self.status()
        return cdr.serialize(diag.diagnostics(self.last_stamp_ns or 0, self.diagnostic_name,
                                              self.hardware_id, level, message, self.values()))

    def error_report(self, error: BaseException) -> bytes:
        """Serialized diagnostics ERROR naming ``error``, at the failed sample's time."""
        return cdr.serialize(diag.diagnostics(self._current_ns, self.diagnostic_name,
                                              self.hardware_id, "ERROR", str(error),
                                              self.values()))

    def summary(self) -> str:
        """One line for the end of a run."""
        s = self.stats
        text = f"received {s.received}, processed {s.processed}, dropped {s.drops}"
        if len(self._inputs) > 1:
            text += f", unpaired {self.unpaired}, incomplete at the end {self.pending}"
        return text


@cache
def _starts_with_header(type_name: str) -> bool:
    """Whether a message type's first field is a std_msgs/Header (its stamp at bytes 4-12)."""
    fields = message_class(type_name).get_fields_and_field_types()
    return next(iter(fields.items()), None) == ("header", "std_msgs/Header")


__all__ = ["DropCounter", "MessageContractError", "Outputs", "SampleStage", "StageConfig",
           "StageStats", "config_from_parameters"]
