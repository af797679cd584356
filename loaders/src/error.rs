//! One error type for the loaders: every message names the file and, where there is one, the
//! field, so a curator can find the problem without a debugger.

use crate::bytes_source::ByteError;

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum LoadError {
    #[error(transparent)]
    Bytes(#[from] ByteError),
    /// A field (JSON key, TOML key, parquet column, XML attribute) is missing or wrong.
    #[error("{file}: `{field}`: {message}")]
    Field { file: String, field: String, message: String },
    /// The file as a whole is unreadable (truncated parquet, corrupt mp4, not XML...).
    #[error("{file}: {message}")]
    File { file: String, message: String },
}

impl LoadError {
    pub fn field(file: impl Into<String>, field: impl Into<String>, message: impl std::fmt::Display) -> Self {
        LoadError::Field { file: file.into(), field: field.into(), message: message.to_string() }
    }

    pub fn file(file: impl Into<String>, message: impl std::fmt::Display) -> Self {
        LoadError::File { file: file.into(), message: message.to_string() }
    }
}
