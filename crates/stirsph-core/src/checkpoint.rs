//! The checkpoint file: everything the rest of a run depends on, in a compact binary form whose
//! size does not grow with the run's length.
//!
//! Layout: MAGIC (8 bytes), the format version (u32, little endian), the build that wrote it
//! (u32 length + UTF-8), the payload's length (u64) and the payload: the `Checkpoint` in
//! postcard's serde encoding (floats as their 8 IEEE bytes, so they are restored exactly).
//! A file that is not a checkpoint, a checkpoint of another format version (the JSON
//! checkpoints of stirsph before format 2 among them) and a truncated one are refused with a
//! message that says which; nothing is ever read approximately.
use crate::sim::Checkpoint;

pub const MAGIC: &[u8; 8] = b"STIRSPH\x01";
/// Format 1 was the JSON of `Checkpoint` without the schemes' caches (before 2026-12-20);
/// format 2 added them and is binary; format 3 adds the material-point histories (`history.rs`)
/// and the last solve's time; format 4 adds the strain histories (`strain_history.rs`) and the
/// material keys activation_energy, stir_strain_rate and grain_size; format 5 the quasi-static
/// keys heating_between_solves and refresh_heating_change and the last step's heat; format 6 the
/// key picard_method, the per-iteration Picard changes of a solve and the most iterations per solve;
/// format 8 the key thermal.conduction; format 9 the key solver.quasi_static.wall_layer and the
/// wall layer's part of the last solve's heating.
pub const FORMAT_VERSION: u32 = 9;

/// The build: the crate's version and the git commit it was built from.
pub fn build_id() -> String {
    format!("{}+{}", env!("CARGO_PKG_VERSION"), env!("STIRSPH_GIT_COMMIT"))
}

/// What the header says.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    pub format: u32,
    pub build: String,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CheckpointError {
    #[error("not a stirsph checkpoint ({0})")]
    Foreign(String),
    #[error("checkpoint format {found} (written by stirsph {build}); this build ({this}) reads format {FORMAT_VERSION} only: it cannot continue that run exactly, rerun the case")]
    Version { found: u32, build: String, this: String },
    #[error("damaged checkpoint: {0}")]
    Damaged(String),
}

pub fn encode(c: &Checkpoint) -> Vec<u8> {
    let payload = postcard::to_allocvec(c).expect("a checkpoint always serialises");
    let build = build_id();
    let mut out = Vec::with_capacity(payload.len() + 64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(build.len() as u32).to_le_bytes());
    out.extend_from_slice(build.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

fn take<'a>(bytes: &mut &'a [u8], n: usize, what: &str) -> Result<&'a [u8], CheckpointError> {
    if bytes.len() < n {
        return Err(CheckpointError::Damaged(format!("the file ends inside the {what}")));
    }
    let (head, rest) = bytes.split_at(n);
    *bytes = rest;
    Ok(head)
}

/// The header alone.
pub fn header(mut bytes: &[u8]) -> Result<Header, CheckpointError> {
    read_header(&mut bytes)
}

fn read_header(bytes: &mut &[u8]) -> Result<Header, CheckpointError> {
    if bytes.first() == Some(&b'{') {
        return Err(CheckpointError::Version { found: 1, build: "before 2026-12-20".into(), this: build_id() });
    }
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(CheckpointError::Foreign("it does not start with the checkpoint signature".into()));
    }
    take(bytes, MAGIC.len(), "signature")?;
    let format = u32::from_le_bytes(take(bytes, 4, "format version")?.try_into().unwrap());
    let len = u32::from_le_bytes(take(bytes, 4, "build")?.try_into().unwrap()) as usize;
    let build = String::from_utf8_lossy(take(bytes, len, "build")?).into_owned();
    Ok(Header { format, build })
}

/// The checkpoint and its header; an error for anything this build cannot read exactly.
pub fn decode(mut bytes: &[u8]) -> Result<(Checkpoint, Header), CheckpointError> {
    let h = read_header(&mut bytes)?;
    if h.format != FORMAT_VERSION {
        return Err(CheckpointError::Version { found: h.format, build: h.build, this: build_id() });
    }
    let len = u64::from_le_bytes(take(&mut bytes, 8, "payload length")?.try_into().unwrap()) as usize;
    let payload = take(&mut bytes, len, "payload")?;
    if !bytes.is_empty() {
        return Err(CheckpointError::Damaged(format!("{} bytes after the payload", bytes.len())));
    }
    let c: Checkpoint = postcard::from_bytes(payload).map_err(|e| CheckpointError::Damaged(format!("the payload does not decode: {e}")))?;
    Ok((c, h))
}
