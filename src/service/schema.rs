//! OpenAPI schemas for the wire types whose serde form is not their Rust shape: points and vectors
//! are `[x, y]` (image) and `[x, y, z]` (camera frame), a region of interest is `[x0, y0, x1, y1]`, and bytes (image bodies and parts, PNG
//! answers) are a binary string, not the array of integers a `Vec<u8>` would be documented as.

use crate::geometry::{Vec2, Vec3Schema};
use crate::params::{Pixel, Roi};
use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Schema, Type};
use utoipa::openapi::{KnownFormat, RefOr, SchemaFormat};
use utoipa::{PartialSchema, ToSchema};

fn fixed_array(len: usize, item: Type, format: KnownFormat, description: &str) -> RefOr<Schema> {
    ArrayBuilder::new()
        .items(
            ObjectBuilder::new()
                .schema_type(item)
                .format(Some(SchemaFormat::KnownFormat(format))),
        )
        .min_items(Some(len))
        .max_items(Some(len))
        .description(Some(description))
        .into()
}

impl PartialSchema for Vec2 {
    fn schema() -> RefOr<Schema> {
        fixed_array(
            2,
            Type::Number,
            KnownFormat::Double,
            "[x, y] in the image frame (x right, y down), px for points; unit length for normals",
        )
    }
}

impl ToSchema for Vec2 {
    fn name() -> std::borrow::Cow<'static, str> {
        "Vec2".into()
    }
}

impl PartialSchema for Vec3Schema {
    fn schema() -> RefOr<Schema> {
        fixed_array(
            3,
            Type::Number,
            KnownFormat::Double,
            "[x, y, z] in the rectified left camera's optical frame (x right, y down, z forward), \
             m for points; unit length for directions",
        )
    }
}

impl ToSchema for Vec3Schema {
    fn name() -> std::borrow::Cow<'static, str> {
        "Vec3".into()
    }
}

impl PartialSchema for Roi {
    fn schema() -> RefOr<Schema> {
        fixed_array(
            4,
            Type::Integer,
            KnownFormat::Int32,
            "[x0, y0, x1, y1]: the pixels x0 <= x < x1, y0 <= y < y1",
        )
    }
}

impl ToSchema for Roi {}

impl PartialSchema for Pixel {
    fn schema() -> RefOr<Schema> {
        fixed_array(
            2,
            Type::Integer,
            KnownFormat::Int32,
            "[x, y]: a pixel's column and row",
        )
    }
}

impl ToSchema for Pixel {}

/// Raw bytes on the wire: an image body or part, a PNG answer.
pub struct Binary;

impl PartialSchema for Binary {
    fn schema() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary)))
            .description(Some("Raw bytes (an image file, or the PNG answer)"))
            .into()
    }
}

impl ToSchema for Binary {}
