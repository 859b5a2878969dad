//! Outputs: files written atomically, and the human-readable scene summary of
//! `skylight check`.

pub mod atomic;
pub mod number;
pub mod plot;
pub mod summary;
pub mod text;
pub mod verdict;

pub use atomic::{
    check_output_path, check_outputs, check_picture_name, commit_all, commit_set, write_atomic,
    PictureFormat, Prepared, Streamed,
};
pub use summary::scene_summary;
