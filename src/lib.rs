pub mod error;
pub mod material;
