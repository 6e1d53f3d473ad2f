//! MCAP output through the `mcap` crate (uncompressed chunks, with the summary and indexes):
//! the dataset export `twin export --format mcap [--profile foxglove|ros2]` ([`dataset`]) and
//! `twin run --out`'s `run.mcap` ([`run`]); and the reading of such files back ([`read_topics`]),
//! which `twin eval` uses for the truth.
//!
//! Profiles: [`foxglove`] (JSON messages with JSON schemas) and [`ros2`] (CDR messages with
//! `ros2msg` schemas, [`cdr`]). Times: `log_time` = `publish_time` = the sample time in integer
//! nanoseconds from the start of the run; message stamps are the same time.

/// A small CDR encoder for ROS 2 messages.
pub mod cdr;
/// `twin export --format mcap`.
pub mod dataset;
/// The `foxglove` MCAP profile.
pub mod foxglove;
/// The `ros2` MCAP profile.
pub mod ros2;
/// `run.mcap` of `twin run --out`.
pub mod run;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// Which message encoding an MCAP file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Profile {
    /// Foxglove schemas, JSON messages (Foxglove's own panels read them).
    #[default]
    Foxglove,
    /// ROS 2 messages, CDR (rosbag2 and `mcap_ros2` read them).
    Ros2,
}

/// An MCAP file being written: channels by topic.
pub struct McapOut {
    w: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
    path: PathBuf,
}

impl McapOut {
    /// Creates `path` with the header profile (`""` for Foxglove JSON, `"ros2"`).
    pub fn create(path: &Path, profile: &str) -> Result<Self> {
        let f = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let w = mcap::WriteOptions::new()
            .profile(profile)
            .library(format!("vslam-twin {}", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .create(BufWriter::with_capacity(1 << 20, f))
            .with_context(|| format!("starting MCAP {}", path.display()))?;
        Ok(McapOut {
            w,
            channels: BTreeMap::new(),
            sequence: 0,
            path: path.to_path_buf(),
        })
    }

    /// Adds a JSON channel whose schema is [`foxglove::schema`]`(schema_name)`.
    pub fn json_channel(&mut self, topic: &str, schema_name: &str) -> Result<()> {
        let schema = foxglove::schema(schema_name)
            .with_context(|| format!("no JSON schema for {schema_name}"))?;
        let text = serde_json::to_vec(&schema)?;
        self.channel(topic, schema_name, "jsonschema", &text, "json")
    }

    /// Adds a channel.
    pub fn channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema: &[u8],
        message_encoding: &str,
    ) -> Result<()> {
        self.channel_with(
            topic,
            schema_name,
            schema_encoding,
            schema,
            message_encoding,
            &BTreeMap::new(),
        )
    }

    /// Adds a CDR channel of the `ros2` profile: `ros2msg` schema, and the channel metadata
    /// `offered_qos_profiles` the profile requires (empty: no offered QoS recorded, so a player
    /// uses its defaults).
    pub fn ros2_channel(&mut self, topic: &str, type_name: &str, definition: &str) -> Result<()> {
        let meta = BTreeMap::from([("offered_qos_profiles".to_string(), String::new())]);
        self.channel_with(
            topic,
            type_name,
            "ros2msg",
            definition.as_bytes(),
            "cdr",
            &meta,
        )
    }

    fn channel_with(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema: &[u8],
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<()> {
        let sid = self.w.add_schema(schema_name, schema_encoding, schema)?;
        let cid = self.w.add_channel(sid, topic, message_encoding, metadata)?;
        self.channels.insert(topic.to_string(), cid);
        Ok(())
    }

    /// Writes one message on `topic` at `t_ns`.
    pub fn write(&mut self, topic: &str, t_ns: u64, data: &[u8]) -> Result<()> {
        let Some(&channel_id) = self.channels.get(topic) else {
            bail!("MCAP channel {topic} was not added");
        };
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        self.w
            .write_to_known_channel(&header, data)
            .with_context(|| format!("writing {topic} to {}", self.path.display()))
    }

    /// Writes a JSON message.
    pub fn write_json(&mut self, topic: &str, t_ns: u64, v: &serde_json::Value) -> Result<()> {
        let bytes = serde_json::to_vec(v)?;
        self.write(topic, t_ns, &bytes)
    }

    /// Writes the summary and footer and flushes the file.
    pub fn finish(mut self) -> Result<()> {
        self.w
            .finish()
            .with_context(|| format!("finishing {}", self.path.display()))?;
        Ok(())
    }
}

/// One message read back.
#[derive(Debug, Clone)]
pub struct McapMessage {
    /// Topic.
    pub topic: String,
    /// Schema name (empty without schema).
    pub schema: String,
    /// Message encoding (`json`, `cdr`, …).
    pub encoding: String,
    /// Log time, ns.
    pub log_time: u64,
    /// Payload.
    pub data: Vec<u8>,
}

/// Every message on the given topics (all topics when `topics` is empty), in file order.
pub fn read_topics(path: &Path, topics: &[&str]) -> Result<Vec<McapMessage>> {
    let buf = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let stream =
        mcap::MessageStream::new(&buf).with_context(|| format!("{}: not MCAP", path.display()))?;
    let mut out = Vec::new();
    for m in stream {
        let m = m.with_context(|| format!("{}: corrupt MCAP", path.display()))?;
        if !topics.is_empty() && !topics.contains(&m.channel.topic.as_str()) {
            continue;
        }
        out.push(McapMessage {
            topic: m.channel.topic.clone(),
            schema: m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            encoding: m.channel.message_encoding.clone(),
            log_time: m.log_time,
            data: m.data.into_owned(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Vector3};

    #[test]
    fn round_trip_through_the_mcap_crate_reader() {
        let dir = std::env::temp_dir().join(format!("twin-mcap-rt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rt.mcap");
        let p = Isometry3::new(Vector3::new(1.25, -0.5, 0.0), Vector3::z() * 0.3);
        let tf = ros2::tf_message(1_500_000_000, &[("world", "base_link", p)]);
        let tf_schema = ros2::schemas()
            .into_iter()
            .find(|(n, _)| *n == ros2::TF_TYPE)
            .unwrap()
            .1;
        let mut out = McapOut::create(&path, "").unwrap();
        out.json_channel("/truth/pose", "foxglove.PoseInFrame")
            .unwrap();
        out.channel("/tf", ros2::TF_TYPE, "ros2msg", tf_schema.as_bytes(), "cdr")
            .unwrap();
        let pose = foxglove::pose_in_frame(1_500_000_000, "world", &p);
        out.write_json("/truth/pose", 1_500_000_000, &pose).unwrap();
        out.write("/tf", 1_500_000_000, &tf).unwrap();
        out.write_json("/truth/pose", 2_000_000_000, &pose).unwrap();
        assert!(out.write("/nope", 0, b"").is_err());
        out.finish().unwrap();

        // Messages, in order, with their channels and schemas.
        let all = read_topics(&path, &[]).unwrap();
        let topics: Vec<_> = all.iter().map(|m| m.topic.as_str()).collect();
        assert_eq!(topics, ["/truth/pose", "/tf", "/truth/pose"]);
        assert_eq!(all[1].data, tf);
        assert_eq!(
            (all[1].schema.as_str(), all[1].encoding.as_str()),
            (ros2::TF_TYPE, "cdr")
        );
        let back: serde_json::Value = serde_json::from_slice(&all[0].data).unwrap();
        assert_eq!(back, pose);
        assert_eq!(back["pose"]["position"]["x"].as_f64(), Some(1.25));
        assert_eq!(all[2].log_time, 2_000_000_000);
        assert_eq!(read_topics(&path, &["/tf"]).unwrap().len(), 1);

        // The summary: schemas with their encodings, and statistics.
        let buf = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&buf).unwrap().expect("summary");
        let stats = summary.stats.expect("statistics");
        assert_eq!((stats.message_count, stats.channel_count), (3, 2));
        let mut schemas: Vec<_> = summary
            .schemas
            .values()
            .map(|s| (s.name.clone(), s.encoding.clone()))
            .collect();
        schemas.sort();
        assert_eq!(
            schemas,
            [
                ("foxglove.PoseInFrame".into(), "jsonschema".into()),
                (ros2::TF_TYPE.to_string(), "ros2msg".to_string())
            ]
        );
        let schema_text = &summary
            .schemas
            .values()
            .find(|s| s.encoding == "jsonschema")
            .unwrap()
            .data;
        let schema: serde_json::Value = serde_json::from_slice(schema_text).unwrap();
        assert_eq!(schema["title"], "foxglove.PoseInFrame");
        assert_eq!(
            schema["properties"]["pose"]["properties"]["orientation"]["title"],
            "foxglove.Quaternion"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
