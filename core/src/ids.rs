//! Identifier newtypes. A [`ClipId`] becomes a directory name and a URL segment, so it is
//! parsed once, strictly, and then trusted everywhere.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Why a string is not a valid identifier.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IdError {
    #[error("clip id is empty")]
    Empty,
    #[error("clip id {0:?} is longer than 64 characters")]
    TooLong(String),
    #[error("clip id {0:?} may only contain ASCII letters, digits, '-' and '_'")]
    BadCharacter(String),
}

/// A clip identifier: 1–64 characters of `[A-Za-z0-9_-]`, so it is always a safe directory
/// name (no `..`, no `/`) and a safe URL path segment.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema), schema(value_type = String))]
pub struct ClipId(String);

impl ClipId {
    pub fn parse(s: impl Into<String>) -> Result<Self, IdError> {
        let s = s.into();
        if s.is_empty() {
            return Err(IdError::Empty);
        }
        if s.len() > 64 {
            return Err(IdError::TooLong(s));
        }
        if !s
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
        {
            return Err(IdError::BadCharacter(s));
        }
        Ok(Self(s))
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl TryFrom<String> for ClipId {
    type Error = IdError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        Self::parse(s)
    }
}

impl From<ClipId> for String {
    fn from(id: ClipId) -> Self {
        id.0
    }
}

impl fmt::Display for ClipId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// A track (object) identifier, unique within one clip. Every simulated agent has one; an
/// agent becomes a *track* in `clip.json` when it is visible enough in at least one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema), schema(value_type = u32))]
pub struct TrackId(pub u32);

impl fmt::Display for TrackId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_ids_that_could_escape_a_directory_are_rejected() {
        for bad in ["", "..", "a/b", "a b", "ü", &"x".repeat(65)] {
            assert!(ClipId::parse(bad).is_err(), "{bad:?} should be rejected");
        }
        assert_eq!(
            ClipId::parse("clip-0007_a").map(|c| c.to_string()),
            Ok("clip-0007_a".into())
        );
    }
}
