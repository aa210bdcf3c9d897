"""The online session (``coadapt serve``): the latency a study accepts and the bounds on the browser's
messages.

A web session runs the same protocol as a local one; this section holds only what the network adds.

- ``max_rtt_ms`` (150 ms): above it the running episode pauses (the physics waits) with a message, and
  the pause is recorded. The figure is the ITU-T G.114 limit for interactive exchanges (150 ms of one-way
  delay keeps a conversation transparent), taken here for the round trip because the participant's press
  travels one way and its consequences (rumble, picture) the other. Jay, Glencross & Hubbold (2007, ACM
  TOCHI 14(2)) found target-acquisition performance with haptic and visual feedback degrading from about
  50 ms of added delay and sharply beyond 187 ms; 150 ms stays below the sharp loss. At the paper's 50 Hz
  agent rate it is 7.5 agent ticks on top of the one-tick unit delay of every device.
- ``ping_interval_ms`` (500 ms): how often the round-trip time and the clock offset are measured; half a
  second keeps both current within the human reaction time (~200-300 ms) while costing < 0.1 % of the
  link's messages at the agent rate.
- ``max_message_bytes`` (2048 B) and ``max_messages_per_s`` (250 /s): one input message is ~100 B and the
  page sends one per agent tick (50 /s) plus pongs and page moves; five times the agent rate and twenty
  times the largest legitimate message (a free-text answer of the protocol's longest line is sent in
  pieces) leave room for bursts while a flood or an oversized frame closes the socket (code 1008).
"""

from __future__ import annotations

from pydantic import Field

from coadapt_study.protocol.base import Int, StrictModel


class OnlineConfig(StrictModel):
    """The online (browser) session's latency limit and message bounds (see the module docstring)."""

    max_rtt_ms: Int = Field(
        ge=20,
        le=1000,
        description="largest round-trip time a study accepts, ms; above it the episode pauses (ITU-T G.114: "
        "150 ms for interactive exchanges)",
    )
    ping_interval_ms: Int = Field(
        ge=100,
        le=5000,
        description="period of the pings that measure the round-trip time and the clock offset, ms",
    )
    max_message_bytes: Int = Field(
        ge=256, le=65536, description="largest WebSocket message accepted from a browser, bytes"
    )
    max_messages_per_s: Int = Field(
        ge=60,
        le=2000,
        description="most messages a browser may send in one second (the page sends one per agent tick)",
    )
