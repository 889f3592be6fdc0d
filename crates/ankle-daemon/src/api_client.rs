//! The daemon's HTTP API as its command-line clients use it (`ankle-daemon
//! run`, `ankle-daemon suite`): one client holding the base URL and the
//! token (sent on every request, reads included, so `--protect-reads`
//! daemons work), typed requests and answers, one reading of a refusal,
//! and one way of following a resource until it is finished.

use std::time::Duration;

use reqwest::StatusCode;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::api::error::ErrorBody;

/// Longest a request may take.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(30);
/// Transport failures in a row [`ApiClient::follow`] rides out (the
/// daemon restarting, a busy host) before it gives up.
const FOLLOW_FAILURES: u32 = 20;

/// What went wrong talking to the daemon.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// No HTTP client could be made (TLS backend, resolver).
    #[error("HTTP client: {0}")]
    Setup(reqwest::Error),
    /// The daemon could not be reached.
    #[error("cannot reach the daemon at {base}: {source}")]
    Unreachable {
        /// The daemon's URL.
        base: String,
        /// The transport's words.
        source: reqwest::Error,
    },
    /// The daemon answered with an error status.
    #[error("{method} {url} refused ({status}): {message}")]
    Refused {
        /// `GET` or `POST`.
        method: &'static str,
        /// The resource.
        url: String,
        /// The status.
        status: StatusCode,
        /// `field: message` of the daemon's JSON error, or the body.
        message: String,
    },
    /// The daemon's answer is not what the API documents.
    #[error("unexpected answer to {url}: {source}")]
    Answer {
        /// The resource.
        url: String,
        /// The decoder's words.
        source: reqwest::Error,
    },
}

/// A client of one daemon.
#[derive(Debug, Clone)]
pub struct ApiClient {
    http: reqwest::Client,
    base: String,
    token: Option<String>,
}

impl ApiClient {
    /// A client of the daemon at `url` (`http://127.0.0.1:8080`), with the
    /// bearer `token` when given.
    pub fn new(url: &str, token: Option<&str>) -> Result<Self, ClientError> {
        let http = reqwest::Client::builder()
            .timeout(REQUEST_TIMEOUT)
            .build()
            .map_err(ClientError::Setup)?;
        Ok(Self {
            http,
            base: url.trim_end_matches('/').to_owned(),
            token: token.map(str::to_owned),
        })
    }

    /// The URL of API resource `path` (`/runs/3` → `…/api/v1/runs/3`).
    pub fn url(&self, path: &str) -> String {
        format!("{}/api/v1{path}", self.base)
    }

    /// `POST path` with the JSON `body`; the answer decoded.
    pub async fn post<B: Serialize + ?Sized, T: DeserializeOwned>(
        &self,
        path: &str,
        body: &B,
    ) -> Result<T, ClientError> {
        let url = self.url(path);
        let request = self.authorized(self.http.post(&url)).json(body);
        self.answer("POST", url, request).await
    }

    /// `GET path`, decoded.
    pub async fn get<T: DeserializeOwned>(&self, path: &str) -> Result<T, ClientError> {
        let url = self.url(path);
        let request = self.authorized(self.http.get(&url));
        self.answer("GET", url, request).await
    }

    /// `GET path` every `period`, each answer shown to `seen`, until `done`
    /// says it is finished; rides out [`FOLLOW_FAILURES`] transport
    /// failures in a row, never a refusal.
    pub async fn follow<T: DeserializeOwned>(
        &self,
        path: &str,
        period: Duration,
        mut seen: impl FnMut(&T),
        done: impl Fn(&T) -> bool,
    ) -> Result<T, ClientError> {
        let mut failures = 0;
        loop {
            match self.get::<T>(path).await {
                Ok(v) => {
                    failures = 0;
                    seen(&v);
                    if done(&v) {
                        return Ok(v);
                    }
                    tokio::time::sleep(period).await;
                }
                Err(e @ ClientError::Unreachable { .. }) => {
                    failures += 1;
                    if failures > FOLLOW_FAILURES {
                        return Err(e);
                    }
                    tokio::time::sleep(Duration::from_millis(250)).await;
                }
                Err(e) => return Err(e),
            }
        }
    }

    fn authorized(&self, request: reqwest::RequestBuilder) -> reqwest::RequestBuilder {
        match &self.token {
            Some(t) => request.bearer_auth(t),
            None => request,
        }
    }

    async fn answer<T: DeserializeOwned>(
        &self,
        method: &'static str,
        url: String,
        request: reqwest::RequestBuilder,
    ) -> Result<T, ClientError> {
        let response = request
            .send()
            .await
            .map_err(|source| ClientError::Unreachable {
                base: self.base.clone(),
                source,
            })?;
        let status = response.status();
        if !status.is_success() {
            let text = response.text().await.unwrap_or_default();
            return Err(ClientError::Refused {
                method,
                url,
                status,
                message: refusal(&text),
            });
        }
        response
            .json()
            .await
            .map_err(|source| ClientError::Answer { url, source })
    }
}

/// The words of a refusal's body: `field: message` of the daemon's JSON
/// error, or the body as it came when it is not one.
pub fn refusal(body: &str) -> String {
    match serde_json::from_str::<ErrorBody>(body) {
        Ok(e) => format!(
            "{}{}",
            e.field.map(|f| format!("{f}: ")).unwrap_or_default(),
            e.message
        ),
        Err(_) => body.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_reads_field_and_message() {
        let body =
            r#"{"error":"validation_failed","field":"load_kg","message":"must be within [0, 10]"}"#;
        assert_eq!(refusal(body), "load_kg: must be within [0, 10]");
        assert_eq!(refusal("<html>"), "<html>");
    }

    #[test]
    fn resources_are_under_the_api() {
        let c = ApiClient::new("http://127.0.0.1:8080/", Some("t")).expect("client");
        assert_eq!(c.url("/runs/3"), "http://127.0.0.1:8080/api/v1/runs/3");
    }
}
