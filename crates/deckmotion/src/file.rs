//! The only I/O of the crate: reading the RAO table and the replay record that parameters name.
use std::path::Path;

use crate::rao::RaoTable;
use crate::replay::Record;
use crate::DeckError;

fn read(path: &Path) -> Result<String, DeckError> {
    std::fs::read_to_string(path).map_err(|e| DeckError::Io { path: path.display().to_string(), msg: e.to_string() })
}

/// Read and parse an RAO table (docs/deck-landing.md).
pub fn read_rao(path: &Path) -> Result<RaoTable, DeckError> {
    RaoTable::parse(&read(path)?, &path.display().to_string())
}

/// Read and parse a replay record (docs/deck-landing.md).
pub fn read_replay(path: &Path) -> Result<Record, DeckError> {
    Record::parse(&read(path)?, &path.display().to_string())
}
