//! Prometheus text metrics: HTTP requests by route and status, request latency, jobs
//! submitted; job counts by status and queue depth are read from the store at scrape.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Mutex;
use std::time::Duration;

/// Latency histogram bucket bounds (s).
const BUCKETS: [f64; 10] = [0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 1.0, 5.0];

#[derive(Default)]
struct Histogram {
    counts: [u64; BUCKETS.len()],
    count: u64,
    sum: f64,
}

impl Histogram {
    fn observe(&mut self, v: f64) {
        for (c, b) in self.counts.iter_mut().zip(BUCKETS) {
            if v <= b {
                *c += 1;
            }
        }
        self.count += 1;
        self.sum += v;
    }

    fn render(&self, out: &mut String, name: &str, labels: &str) {
        for (c, b) in self.counts.iter().zip(BUCKETS) {
            let _ = writeln!(out, "{name}_bucket{{{labels}le=\"{b}\"}} {c}");
        }
        let _ = writeln!(out, "{name}_bucket{{{labels}le=\"+Inf\"}} {}", self.count);
        let _ = writeln!(
            out,
            "{name}_sum{{{}}} {}",
            labels.trim_end_matches(','),
            self.sum
        );
        let _ = writeln!(
            out,
            "{name}_count{{{}}} {}",
            labels.trim_end_matches(','),
            self.count
        );
    }
}

#[derive(Default)]
pub struct Metrics {
    requests: Mutex<BTreeMap<(String, String, u16), u64>>,
    latency: Mutex<BTreeMap<String, Histogram>>,
    submitted: Mutex<u64>,
}

impl Metrics {
    pub fn http_request(&self, method: &str, route: &str, status: u16, elapsed: Duration) {
        *self
            .requests
            .lock()
            .expect("metrics lock")
            .entry((method.to_string(), route.to_string(), status))
            .or_default() += 1;
        self.latency
            .lock()
            .expect("metrics lock")
            .entry(route.to_string())
            .or_default()
            .observe(elapsed.as_secs_f64());
    }

    pub fn job_submitted(&self) {
        *self.submitted.lock().expect("metrics lock") += 1;
    }

    pub fn render(
        &self,
        job_counts: &[(&str, i64)],
        job_durations: Option<(u64, f64)>,
        submission_transactions: Option<u64>,
    ) -> String {
        let mut out = String::new();
        out.push_str("# HELP dcr_jobs Jobs by status.\n# TYPE dcr_jobs gauge\n");
        for (status, n) in job_counts {
            let _ = writeln!(out, "dcr_jobs{{status=\"{status}\"}} {n}");
        }
        let queued = job_counts
            .iter()
            .find(|(s, _)| *s == "queued")
            .map_or(0, |(_, n)| *n);
        let _ = writeln!(
            out,
            "# HELP dcr_queue_depth Queued jobs.\n# TYPE dcr_queue_depth gauge\ndcr_queue_depth {queued}"
        );
        let _ = writeln!(
            out,
            "# HELP dcr_jobs_submitted_total Jobs accepted by this node.\n# TYPE dcr_jobs_submitted_total counter\ndcr_jobs_submitted_total {}",
            self.submitted.lock().expect("metrics lock")
        );
        if let Some(n) = submission_transactions {
            let _ = writeln!(
                out,
                "# HELP dcr_store_submission_transactions_total Transactions that stored submissions (a group commit puts every submission pending on this node when one starts into it).\n# TYPE dcr_store_submission_transactions_total counter\ndcr_store_submission_transactions_total {n}"
            );
        }
        if let Some((count, sum)) = job_durations {
            let _ = writeln!(
                out,
                "# HELP dcr_job_duration_seconds Run time of finished jobs.\n# TYPE dcr_job_duration_seconds summary\ndcr_job_duration_seconds_count {count}\ndcr_job_duration_seconds_sum {sum}"
            );
        }
        let cache = crate::mechanism::cache::usage();
        let _ = writeln!(
            out,
            "# HELP dcr_evaluation_cache_bytes Wrench decompositions kept for reuse (--evaluation-cache-mb).\n# TYPE dcr_evaluation_cache_bytes gauge\ndcr_evaluation_cache_bytes {}\n# HELP dcr_evaluation_cache_entries Engine and profile pairs kept.\n# TYPE dcr_evaluation_cache_entries gauge\ndcr_evaluation_cache_entries {}\n# HELP dcr_evaluation_cache_lookups_total Lookups of a decomposition by a job of this process, by whether it was kept.\n# TYPE dcr_evaluation_cache_lookups_total counter\ndcr_evaluation_cache_lookups_total{{result=\"hit\"}} {}\ndcr_evaluation_cache_lookups_total{{result=\"miss\"}} {}",
            cache.bytes, cache.entries, cache.hits, cache.misses
        );
        out.push_str("# HELP dcr_http_requests_total HTTP requests.\n# TYPE dcr_http_requests_total counter\n");
        for ((method, route, status), n) in self.requests.lock().expect("metrics lock").iter() {
            let _ = writeln!(
                out,
                "dcr_http_requests_total{{method=\"{method}\",route=\"{route}\",status=\"{status}\"}} {n}"
            );
        }
        out.push_str(
            "# HELP dcr_http_request_duration_seconds HTTP request latency.\n# TYPE dcr_http_request_duration_seconds histogram\n",
        );
        for (route, h) in self.latency.lock().expect("metrics lock").iter() {
            h.render(
                &mut out,
                "dcr_http_request_duration_seconds",
                &format!("route=\"{route}\","),
            );
        }
        out
    }
}
