//! The handshake (book: remote.md#handshake): the client's `Hello` states the protocol version,
//! the token, the run (network step, start and stop time, lag and batch) and the coupling
//! layout; the server checks all of it against its own model and answers `Welcome` (its
//! structure step and sub-steps) or `Refuse` (the first difference, in words).

use super::wire::{BodyReader, FrameWriter, LinkError};
use crate::cosim::exchange::{Direction, ExchangeLayout};
use crate::model::MAX_EXCHANGE_LAG_STEPS;

/// The four bytes a `Hello` starts with.
pub const MAGIC: [u8; 4] = *b"PCSM";
/// This protocol's version; a peer with another is refused.
pub const PROTOCOL_VERSION: u16 = 1;

/// One exchanged quantity as it goes over the wire.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WireQuantity {
    /// To the structure or to the network.
    pub direction: Direction,
    /// The coupling's name.
    pub coupling: String,
    /// The coupling's kind.
    pub kind: String,
    /// The quantity's name.
    pub name: String,
    /// Its unit.
    pub unit: String,
}

/// The layout as it goes over the wire.
pub fn wire_layout(layout: &ExchangeLayout) -> Vec<WireQuantity> {
    layout
        .quantities
        .iter()
        .map(|q| WireQuantity {
            direction: q.direction,
            coupling: q.coupling.clone(),
            kind: q.kind.into(),
            name: q.name.into(),
            unit: q.unit.into(),
        })
        .collect()
}

/// The client's opening message.
#[derive(Clone, Debug, PartialEq)]
pub struct Hello {
    /// The client's protocol version.
    pub version: u16,
    /// The shared token (empty: none).
    pub token: String,
    /// The client's model, for messages.
    pub model: String,
    /// The network's time step [s].
    pub dt_network_s: f64,
    /// The time the run starts at [s].
    pub start_time_s: f64,
    /// The time the run stops at [s].
    pub stop_time_s: f64,
    /// Network steps by which the structure's answer may arrive late (0: lock-step, each step
    /// answered before the next; book: theory/coupling.md#exchange-lag).
    pub lag_steps: u32,
    /// Network steps per `Steps` message (1 in lock-step, at most `lag_steps + 1`).
    pub batch_steps: u32,
    /// The structure sub-steps the client's model expects (0: no expectation).
    pub expected_substeps: u32,
    /// The structure step the client's model expects [s] (0: no expectation).
    pub expected_structure_step_s: f64,
    /// Every exchanged quantity.
    pub layout: Vec<WireQuantity>,
}

impl Hello {
    /// Writes the body.
    pub fn write(&self, w: &mut FrameWriter<'_>) {
        w.bytes(&MAGIC)
            .u16(self.version)
            .str(&self.token)
            .str(&self.model)
            .f64(self.dt_network_s)
            .f64(self.start_time_s)
            .f64(self.stop_time_s)
            .u32(self.lag_steps)
            .u32(self.batch_steps)
            .u32(self.expected_substeps)
            .f64(self.expected_structure_step_s)
            .u32(self.layout.len() as u32);
        for q in &self.layout {
            w.u8(match q.direction {
                Direction::ToStructure => 0,
                Direction::ToNetwork => 1,
            })
            .str(&q.coupling)
            .str(&q.kind)
            .str(&q.name)
            .str(&q.unit);
        }
    }

    /// Reads a body. A body that does not start with the magic bytes is not from percussim;
    /// another version is returned as it is, for the caller to refuse by name.
    pub fn read(body: &[u8]) -> Result<Hello, LinkError> {
        let mut r = BodyReader::new(body, "Hello");
        if r.bytes(4)? != MAGIC {
            return Err(LinkError::Garbage(
                "a Hello that does not start with `PCSM`: not a percussim client".into(),
            ));
        }
        let version = r.u16()?;
        if version != PROTOCOL_VERSION {
            // The rest may be laid out otherwise: stop here.
            return Ok(Hello {
                version,
                token: String::new(),
                model: String::new(),
                dt_network_s: 0.0,
                start_time_s: 0.0,
                stop_time_s: 0.0,
                lag_steps: 0,
                batch_steps: 1,
                expected_substeps: 0,
                expected_structure_step_s: 0.0,
                layout: Vec::new(),
            });
        }
        let token = r.str()?;
        let model = r.str()?;
        let dt_network_s = r.f64()?;
        let start_time_s = r.f64()?;
        let stop_time_s = r.f64()?;
        let lag_steps = r.u32()?;
        let batch_steps = r.u32()?;
        if lag_steps > MAX_EXCHANGE_LAG_STEPS
            || batch_steps == 0
            || batch_steps as u64 > lag_steps as u64 + 1
        {
            return Err(LinkError::Garbage(format!(
                "a Hello with {batch_steps} steps per message for a lag of {lag_steps} (expected a lag of at most {MAX_EXCHANGE_LAG_STEPS} and 1 to lag + 1 steps)"
            )));
        }
        let expected_substeps = r.u32()?;
        let expected_structure_step_s = r.f64()?;
        let n = r.u32()? as usize;
        // Each quantity takes at least 9 bytes: a count beyond the body is garbage, and is
        // refused before the list is allocated.
        if n > body.len() / 9 {
            return Err(LinkError::Garbage(format!(
                "a Hello announcing {n} quantities in {} bytes",
                body.len()
            )));
        }
        let mut layout = Vec::with_capacity(n);
        for _ in 0..n {
            let direction = match r.u8()? {
                0 => Direction::ToStructure,
                1 => Direction::ToNetwork,
                d => return Err(LinkError::Garbage(format!("a Hello with direction {d}"))),
            };
            layout.push(WireQuantity {
                direction,
                coupling: r.str()?,
                kind: r.str()?,
                name: r.str()?,
                unit: r.str()?,
            });
        }
        r.end()?;
        Ok(Hello {
            version,
            token,
            model,
            dt_network_s,
            start_time_s,
            stop_time_s,
            lag_steps,
            batch_steps,
            expected_substeps,
            expected_structure_step_s,
            layout,
        })
    }
}

/// The server's answer to an acceptable `Hello`.
#[derive(Clone, Debug, PartialEq)]
pub struct Welcome {
    /// The server's protocol version.
    pub version: u16,
    /// Structure sub-steps per network step.
    pub substeps: u32,
    /// The structure's step [s].
    pub structure_step_s: f64,
    /// The structure's stable step [s].
    pub structure_stable_step_s: f64,
    /// The server's model, for messages.
    pub model: String,
}

impl Welcome {
    /// Writes the body.
    pub fn write(&self, w: &mut FrameWriter<'_>) {
        w.u16(self.version)
            .u32(self.substeps)
            .f64(self.structure_step_s)
            .f64(self.structure_stable_step_s)
            .str(&self.model);
    }

    /// Reads a body.
    pub fn read(body: &[u8]) -> Result<Welcome, LinkError> {
        let mut r = BodyReader::new(body, "Welcome");
        let w = Welcome {
            version: r.u16()?,
            substeps: r.u32()?,
            structure_step_s: r.f64()?,
            structure_stable_step_s: r.f64()?,
            model: r.str()?,
        };
        r.end()?;
        Ok(w)
    }
}

fn describe(q: &WireQuantity) -> String {
    let dir = match q.direction {
        Direction::ToStructure => "network → structure",
        Direction::ToNetwork => "structure → network",
    };
    format!(
        "{} coupling `{}`: {} [{}], {dir}",
        q.kind, q.coupling, q.name, q.unit
    )
}

/// The first difference between the client's layout and the server's, in words; `None` when
/// they are the same.
pub fn layout_difference(client: &[WireQuantity], server: &[WireQuantity]) -> Option<String> {
    for (i, (c, s)) in client.iter().zip(server).enumerate() {
        if c != s {
            return Some(format!(
                "exchanged quantity {} differs: the client has {}, the server {}",
                i + 1,
                describe(c),
                describe(s)
            ));
        }
    }
    match client.len().cmp(&server.len()) {
        std::cmp::Ordering::Equal => None,
        std::cmp::Ordering::Less => Some(format!(
            "the server exchanges {} quantities, the client {}; the first the client lacks: {}",
            server.len(),
            client.len(),
            describe(&server[client.len()])
        )),
        std::cmp::Ordering::Greater => Some(format!(
            "the client exchanges {} quantities, the server {}; the first the server lacks: {}",
            client.len(),
            server.len(),
            describe(&client[server.len()])
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(coupling: &str, name: &str, direction: Direction) -> WireQuantity {
        WireQuantity {
            direction,
            coupling: coupling.into(),
            kind: "cavity".into(),
            name: name.into(),
            unit: "Pa".into(),
        }
    }

    #[test]
    fn a_hello_round_trips_and_a_cut_one_is_garbage() {
        let hello = Hello {
            version: PROTOCOL_VERSION,
            token: "secret".into(),
            model: "m.toml".into(),
            dt_network_s: 1e-6,
            start_time_s: 0.0,
            stop_time_s: 0.4,
            lag_steps: 8,
            batch_steps: 4,
            expected_substeps: 3,
            expected_structure_step_s: 1e-6 / 3.0,
            layout: vec![
                q("a", "c", Direction::ToStructure),
                q("a", "q", Direction::ToNetwork),
            ],
        };
        let mut buf = Vec::new();
        hello.write(&mut FrameWriter::new(&mut buf));
        assert_eq!(Hello::read(&buf).unwrap(), hello);
        for cut in [3, 10, buf.len() - 1] {
            assert!(
                matches!(Hello::read(&buf[..cut]), Err(LinkError::Garbage(_))),
                "{cut}"
            );
        }
        let mut other = buf.clone();
        other[4] = 9;
        assert_eq!(Hello::read(&other).unwrap().version, 9);
    }

    #[test]
    fn the_first_layout_difference_is_named() {
        let a = vec![
            q("a", "c", Direction::ToStructure),
            q("a", "q", Direction::ToNetwork),
        ];
        let mut b = a.clone();
        assert_eq!(layout_difference(&a, &b), None);
        b[1].unit = "m³/s".into();
        let d = layout_difference(&a, &b).unwrap();
        assert!(d.contains("quantity 2") && d.contains("[m³/s]"), "{d}");
        let d = layout_difference(&a, &a[..1]).unwrap();
        assert!(
            d.contains("the server lacks") && d.contains("`a`: q"),
            "{d}"
        );
    }
}
