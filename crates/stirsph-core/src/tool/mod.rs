//! The tool: its motion program and its rigid boundary particles.
pub mod motion;
pub use motion::ToolMotion;
