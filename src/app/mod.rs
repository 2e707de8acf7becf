//! The glue between the simulator, the learning code and the renderer: it turns a world's
//! state into the renderer's plain [`SceneData`](crate::render::SceneData). The
//! interactive frame loop builds on it (issue 5).

pub mod scene;
