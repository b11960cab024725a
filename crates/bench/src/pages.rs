//! `bench --report DIR`: a page per solve, and an index linking them and the comparison.

use anyhow::{Context, Result};
use optcon::{Backend, Run};
use std::path::PathBuf;

/// The per-solve pages of `--report DIR` and their index.
pub struct Pages {
    dir: PathBuf,
    /// (run index, page file name) per solve.
    written: Vec<String>,
}

impl Pages {
    pub fn new(dir: PathBuf) -> Pages {
        Pages {
            dir,
            written: Vec::new(),
        }
    }

    /// Writes the report of one solve as `<model>[-<variant>]-<criterion>-<backend>-nt<N_t>.html`.
    pub fn add(
        &mut self,
        model: &mechanics::ModelFile,
        s: &optcon::Solved,
        backend: Backend,
    ) -> Result<()> {
        let r = &s.run;
        let variant = r
            .variant
            .as_ref()
            .map(|v| format!("-{v}"))
            .unwrap_or_default();
        let name = format!(
            "{}{variant}-{}-{}-nt{}.html",
            r.model, r.criterion, r.backend, r.nt
        );
        let versions = backend.versions();
        let page = optcon::report::solve_page(model, s, &versions);
        optcon::report::write_page(&self.dir, &name, &page)
            .with_context(|| format!("writing {}", self.dir.join(&name).display()))?;
        self.written.push(name);
        Ok(())
    }

    /// `index.html`: every solve with its status and a link to its page, and the comparison.
    pub fn index(&self, runs: &[Run]) -> Result<PathBuf> {
        use report::html::{Block, Cell, Mark, Page, Section};
        let mut page = Page::new("optcon bench");
        page.facts = vec![
            ("solves".into(), runs.len().to_string()),
            (
                "converged".into(),
                runs.iter().filter(|r| r.succeeded()).count().to_string(),
            ),
        ];
        let mut s = Section::new("comparison");
        s.push(Block::Links(vec![(
            "criteria and backends overlaid, the agreement table".into(),
            "comparison.html".into(),
        )]));
        page.sections.push(s);
        let mut s = Section::new("every solve");
        let rows = runs
            .iter()
            .zip(&self.written)
            .map(|(r, file)| {
                vec![
                    Cell::new(r.model.clone()),
                    Cell::new(r.variant.clone().unwrap_or_default()),
                    Cell::new(r.criterion.clone()),
                    Cell::new(r.backend.clone()),
                    Cell::new(r.nt.to_string()),
                    Cell::new(r.status.clone()).mark(if r.succeeded() {
                        Mark::None
                    } else {
                        Mark::Bad
                    }),
                    Cell::new(format!("{:.6e}", r.objective)),
                    Cell::new("report").link(file.clone()),
                ]
            })
            .collect();
        s.push(Block::Table {
            header: [
                "model",
                "variant",
                "criterion",
                "backend",
                "N_t",
                "status",
                "objective",
                "page",
            ]
            .map(String::from)
            .to_vec(),
            rows,
        });
        page.sections.push(s);
        Ok(optcon::report::write_page(&self.dir, "index.html", &page)?)
    }
}
