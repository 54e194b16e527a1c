//! The HTTP service over a real socket: each test starts a server on 127.0.0.1:0 (or the real
//! binary) and talks to it with a real HTTP client.

mod bad_input;
mod endpoints;
mod helpers;
mod jaws;
mod keep_alive;
mod objects;
mod openapi;
#[path = "../../examples/test_rgbd_scenes/render.rs"]
#[allow(dead_code)]
mod render;
mod rgbd;
mod operations;
#[path = "../stereo/scene.rs"]
mod scene;
mod stereo;
