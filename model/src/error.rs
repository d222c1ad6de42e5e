//! Errors of the algorithms (the URDF loader has its own, [`crate::urdf::UrdfError`]).

/// A vector or frame argument that does not fit the model.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("{what} has length {got}, the model needs {expected}")]
    Dimension {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("frame index {0} is out of range")]
    FrameIndex(usize),
    #[error("no frame named '{0}'")]
    UnknownFrame(String),
}

#[inline]
pub(crate) fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), ModelError> {
    if got == expected {
        Ok(())
    } else {
        Err(ModelError::Dimension {
            what,
            expected,
            got,
        })
    }
}
