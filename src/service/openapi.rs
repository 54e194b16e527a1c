//! The OpenAPI document's frame and finish: its info, tags and shared schemas ([`ApiDoc`]), and what
//! the route declarations cannot say ([`finish`]): the parameter tables as query parameters, the
//! `format` parameters, the bearer scheme on `/v1/`, the version. The routes fill in the rest
//! (router.rs).

use super::plan;
use super::problem::Problem;
use super::stereo;
use utoipa::OpenApi;

#[derive(OpenApi)]
#[openapi(
    info(
        title = "graspd",
        description = "Grasp planning for three-finger hands from images of planar objects: the object's \
                       contour, its grasping regions and every force-closure triplet of contacts. Errors \
                       are RFC 9457 problem+json with a stable `code`.",
        license(name = "MIT OR Apache-2.0")
    ),
    tags(
        (name = "planning", description = "Grasp planning and force-closure analysis"),
        (name = "operations", description = "Health, readiness, metrics")
    ),
    components(schemas(Problem))
)]
pub(super) struct ApiDoc;

/// What the route declarations cannot say: the parameter table as query parameters, the bearer
/// scheme, the version.
pub(super) fn finish(api: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
    api.info.version = env!("CARGO_PKG_VERSION").to_string();
    if let Some(op) = api
        .paths
        .paths
        .get_mut("/v1/plan")
        .and_then(|item| item.post.as_mut())
    {
        op.parameters
            .get_or_insert_with(Vec::new)
            .extend(plan::query_parameters().into_iter().map(Into::into));
    }
    // The stereo endpoints take the same names in the query string as in their `params` part.
    type Table = &'static [crate::params::Spec];
    let stereo_tables: [(&str, &[Table]); 3] = [
        (
            "/v1/plan/rgbd",
            &[
                crate::params::PARAMETERS,
                crate::scene::depth::DEPTH_PARAMETERS,
                crate::scene::depth::RGBD_PARAMETERS,
            ],
        ),
        (
            "/v1/plan/stereo",
            &[
                crate::params::PARAMETERS,
                crate::scene::depth::DEPTH_PARAMETERS,
                crate::stereo::STEREO_PARAMETERS,
            ],
        ),
        ("/v1/disparity", &[crate::stereo::STEREO_PARAMETERS]),
    ];
    for (path, tables) in stereo_tables {
        if let Some(op) = api.paths.paths.get_mut(path).and_then(|item| item.post.as_mut()) {
            let parameters = op.parameters.get_or_insert_with(Vec::new);
            for table in tables {
                parameters.extend(plan::table_parameters(table).into_iter().map(Into::into));
            }
        }
    }
    for (path, formats, description) in [
        (
            "/v1/plan/rgbd",
            plan::FORMATS,
            "`json` (default) or `png` (the overlay of the colour image); without it, `Accept: image/png` asks for the overlay",
        ),
        (
            "/v1/plan/stereo",
            plan::FORMATS,
            "`json` (default) or `png` (the overlay of the left image); without it, `Accept: image/png` asks for the overlay",
        ),
        (
            "/v1/disparity",
            stereo::DISPARITY_FORMATS,
            "`png16` (default) or `color`",
        ),
    ] {
        if let Some(op) = api.paths.paths.get_mut(path).and_then(|item| item.post.as_mut()) {
            op.parameters
                .get_or_insert_with(Vec::new)
                .push(plan::format_parameter(formats, description).into());
        }
    }
    let components = api.components.get_or_insert_with(Default::default);
    components.add_security_scheme(
        "cell_key",
        SecurityScheme::Http(
            HttpBuilder::new()
                .scheme(HttpAuthScheme::Bearer)
                .description(Some(
                    "The cell's API key. Required only when the server is configured with api_keys.",
                ))
                .build(),
        ),
    );
    for (path, item) in api.paths.paths.iter_mut() {
        if path.starts_with("/v1/")
            && let Some(op) = item.post.as_mut()
        {
            op.security = Some(vec![
                SecurityRequirement::new("cell_key", Vec::<String>::new()),
                SecurityRequirement::default(),
            ]);
        }
    }
}
