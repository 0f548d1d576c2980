//! The structure in another process or on another machine (book: remote.md).
//!
//! The in-process [`Coupler`](crate::cosim::Coupler) is two halves joined by the flat exchange
//! vectors of [`ExchangeLayout`](crate::cosim::ExchangeLayout). Here a socket joins them: the
//! network's process runs a [`RemoteStructure`] hook (the client, [`NetworkPorts`] on its side),
//! the structure's process a [`Server`] that runs a [`StructureSide`](crate::cosim::StructureSide)
//! for one client at a time ([`serve_connection`]). Both ends compute exactly what the coupler
//! computes in one process, so a remote run gives the same numbers bit for bit.
//!
//! The protocol is small and explicit ([`wire`], [`handshake`], [`report`]): length-prefixed
//! little-endian frames, a versioned `Hello`/`Welcome` that checks the layout of every exchanged
//! number (names, kinds, units), both steps, the sub-steps and the start time, then one `Steps`
//! and one `Results` message per network step, and `Finish`/`Report` at the end. Every fault —
//! a peer that is gone, silent, truncated, speaks garbage or another version, or has another
//! layout — ends the run on both sides with one message naming the peer and the time.
//!
//! [`NetworkPorts`]: crate::cosim::NetworkPorts

mod client;
pub mod handshake;
pub mod report;
mod server;
mod transport;
pub mod wire;

pub use client::{ClientOptions, RemoteReport, RemoteStructure};
pub use handshake::{Hello, Welcome};
pub use report::RunStatus;
pub use server::{serve_connection, ServedRun, Server, ServerOptions};
pub use transport::{Address, Connection, Listener};
pub use wire::{LinkCounters, LinkError};
