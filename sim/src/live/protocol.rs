//! The messages of the Foxglove WebSocket protocol (subprotocol `foxglove.websocket.v1`,
//! <https://github.com/foxglove/ws-protocol/blob/main/docs/spec.md>) that the live view uses:
//! `serverInfo`, `advertise`, `status` (JSON) and Message Data, Time (binary, little-endian)
//! from the server; `subscribe`, `unsubscribe` from clients. Everything else a client sends is
//! answered with a warning status and otherwise ignored.

use serde::Deserialize;
use serde_json::json;

use super::hub::ChannelInfo;

/// The WebSocket subprotocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Binary opcode of a message of a subscription.
pub const OP_MESSAGE_DATA: u8 = 0x01;
/// Binary opcode of the server's clock.
pub const OP_TIME: u8 = 0x02;

/// `serverInfo`: the server's name and its one capability, `time` (the simulation clock).
pub fn server_info(name: &str) -> String {
    json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": ["time"],
        "metadata": {"time": "simulation time, ns from the start of the run"},
    })
    .to_string()
}

/// `advertise` of `channels` (each schema base64 as the protocol asks).
pub fn advertise(channels: &[ChannelInfo]) -> String {
    let list: Vec<_> = channels
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "topic": c.topic,
                "encoding": c.encoding,
                "schemaName": c.schema_name,
                "schema": data_encoding::BASE64.encode(&c.schema),
                "schemaEncoding": c.schema_encoding,
            })
        })
        .collect();
    json!({"op": "advertise", "channels": list}).to_string()
}

/// A `status` message (level 0 info, 1 warning, 2 error).
pub fn status(level: u8, message: &str) -> String {
    json!({"op": "status", "level": level, "message": message}).to_string()
}

/// Message Data: opcode, subscription id, time (ns), payload.
pub fn message_data(subscription: u32, time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(13 + payload.len());
    b.push(OP_MESSAGE_DATA);
    b.extend_from_slice(&subscription.to_le_bytes());
    b.extend_from_slice(&time_ns.to_le_bytes());
    b.extend_from_slice(payload);
    b
}

/// Time: opcode, time (ns).
pub fn time(time_ns: u64) -> Vec<u8> {
    let mut b = Vec::with_capacity(9);
    b.push(OP_TIME);
    b.extend_from_slice(&time_ns.to_le_bytes());
    b
}

/// What a client asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientOp {
    /// `subscribe`: (subscription id, channel id) pairs.
    Subscribe(Vec<(u32, u32)>),
    /// `unsubscribe`: subscription ids.
    Unsubscribe(Vec<u32>),
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Subscription {
    id: u32,
    channel_id: u32,
}

#[derive(Deserialize)]
#[serde(tag = "op", rename_all = "camelCase")]
enum Incoming {
    Subscribe {
        subscriptions: Vec<Subscription>,
    },
    #[serde(rename_all = "camelCase")]
    Unsubscribe {
        subscription_ids: Vec<u32>,
    },
}

/// Parses a client's JSON message; the reason it cannot be served otherwise.
pub fn parse(text: &str) -> Result<ClientOp, String> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let op = v.get("op").and_then(|o| o.as_str()).map(str::to_owned);
    match serde_json::from_value::<Incoming>(v) {
        Ok(Incoming::Subscribe { subscriptions }) => Ok(ClientOp::Subscribe(
            subscriptions.into_iter().map(|s| (s.id, s.channel_id)).collect(),
        )),
        Ok(Incoming::Unsubscribe { subscription_ids }) => Ok(ClientOp::Unsubscribe(subscription_ids)),
        Err(e) => Err(match op {
            Some(op) if op == "subscribe" || op == "unsubscribe" => format!("bad `{op}`: {e}"),
            Some(op) => format!("`{op}` is not supported by this server"),
            None => "a message without `op`".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_subscriptions_and_names_what_it_refuses() {
        assert_eq!(
            parse(r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]}"#),
            Ok(ClientOp::Subscribe(vec![(0, 3), (1, 5)]))
        );
        assert_eq!(
            parse(r#"{"op":"unsubscribe","subscriptionIds":[0,1]}"#),
            Ok(ClientOp::Unsubscribe(vec![0, 1]))
        );
        assert!(parse("{").unwrap_err().contains("not JSON"));
        assert!(
            parse(r#"{"op":"subscribe","subscriptions":[{"id":-1}]}"#)
                .unwrap_err()
                .contains("bad `subscribe`")
        );
        assert!(
            parse(r#"{"op":"setParameters"}"#)
                .unwrap_err()
                .contains("not supported")
        );
        assert!(parse("[1]").unwrap_err().contains("without `op`"));
    }

    #[test]
    fn binary_frames_are_little_endian_with_their_opcode() {
        let m = message_data(0x0102_0304, 0x0a0b, b"xy");
        assert_eq!(m, [1, 4, 3, 2, 1, 0x0b, 0x0a, 0, 0, 0, 0, 0, 0, b'x', b'y']);
        assert_eq!(time(1), [2, 1, 0, 0, 0, 0, 0, 0, 0]);
    }
}
