//! `graspd-agent check`: validate the config, then reach each piece once (a frame from the source,
//! the service's `/healthz`, a heartbeat to the hand) and report, without moving anything.

use crate::camera;
use crate::config::AgentConfig;
use crate::hand;
use crate::planner::GraspdClient;
use crate::safety::SafetyLimits;
use std::time::Duration;

/// One line of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub name: &'static str,
    pub outcome: Result<String, String>,
}

impl Probe {
    pub fn passed(&self) -> bool {
        self.outcome.is_ok()
    }
}

/// Probe everything; a config that loaded is already valid.
pub async fn check(config: &AgentConfig) -> Vec<Probe> {
    let mut report = vec![Probe {
        name: "config",
        outcome: SafetyLimits::from_config(config)
            .map(|l| {
                format!(
                    "valid; workspace {:?}..{:?} m, max plan age {} ms",
                    config.safety.workspace_min_m,
                    config.safety.workspace_max_m,
                    l.max_plan_age.as_millis()
                )
            })
            .map_err(|e| e.to_string()),
    }];

    let camera = match camera::from_config(&config.camera) {
        Ok(mut source) => {
            let described = source.describe();
            match tokio::time::timeout(Duration::from_secs(5), source.next_frame()).await {
                Ok(Ok(f)) => Ok(format!(
                    "{described}: frame {} x {} px from {}",
                    f.width_px, f.height_px, f.origin
                )),
                Ok(Err(e)) => Err(e.to_string()),
                Err(_) => Err(format!("{described}: no frame within 5000 ms")),
            }
        }
        Err(e) => Err(e.to_string()),
    };
    report.push(Probe {
        name: "camera",
        outcome: camera,
    });

    let service = match config.api_key().map_err(|e| e.to_string()).and_then(|key| {
        let base_from_camera = config
            .hand_eye
            .base_from_camera
            .isometry()
            .map_err(|e| e.to_string())?;
        let gripper = config.hand.gripper().map_err(|e| e.to_string())?;
        GraspdClient::new(
            &config.service,
            config.calibration.as_ref(),
            &config.scene,
            &base_from_camera,
            &gripper,
            key,
        )
        .map_err(|e| e.to_string())
    }) {
        Ok(client) => client
            .health()
            .await
            .map(|body| format!("{} /healthz: {}", config.service.url, body.trim()))
            .map_err(|e| e.to_string()),
        Err(e) => Err(e),
    };
    report.push(Probe {
        name: "service",
        outcome: service,
    });

    let hand = match hand::driver_from_config(&config.hand) {
        Ok(driver) => {
            let timeout =
                Duration::from_millis(config.hand.heartbeat_timeout_ms.max(config.hand.ack_timeout_ms));
            match tokio::time::timeout(timeout, driver.heartbeat()).await {
                Ok(Ok(ack)) => Ok(format!(
                    "{}: heartbeat acknowledged in {:.1} ms",
                    driver.describe(),
                    ack.latency.as_secs_f64() * 1e3
                )),
                Ok(Err(e)) => Err(e.to_string()),
                Err(_) => Err(format!(
                    "{}: heartbeat not acknowledged within {} ms",
                    driver.describe(),
                    timeout.as_millis()
                )),
            }
        }
        Err(e) => Err(e.to_string()),
    };
    report.push(Probe {
        name: "hand",
        outcome: hand,
    });
    report
}
