//! The zimorph command line: parses arguments and calls the library.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use zimorph::charset::Charset;

/// The pipeline allocates many small, short-lived vectors per glyph on every thread; mimalloc
/// serves them from thread-local pages (−4 % user time decomposing 400 WenQuanYi hanzi on one
/// thread, for about 40 MB more peak memory in a whole-GB2312 morph).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// mimalloc's `mi_option_purge_delay`: its position in `mi_option_e` in the `mimalloc.h` of
/// libmimalloc-sys 0.1.49 (the same in its mimalloc 2 and 3), which the Rust binding gives no
/// name; Cargo.toml pins that version.
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// Tells mimalloc never to hand freed memory back to the system. Each glyph frees what it
/// allocated a few milliseconds later, and the next glyph's pages, handed back meanwhile, cost a
/// page fault and a zeroing each when touched again. Decomposing all 6763 hanzi of one font
/// took 0.35–0.78 s of system time, 0.08–0.13 s without (about 1 % of the CPU time), for
/// 5–30 MB more peak memory.
fn keep_freed_memory() {
    // SAFETY: sets one of mimalloc's options, by its documented number, to a documented value
    // (-1, never purge); mimalloc reads its options at any time and allows this before or after
    // its first allocation.
    unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, -1) };
}

/// Make new Chinese fonts by morphing between two existing ones.
#[derive(Parser)]
#[command(name = "zimorph", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Morph two fonts: every glyph a fraction T of the way from SOURCE's style to TARGET's.
    Morph {
        /// Source font (t = 0): PATH, or PATH#N for face N of a collection (.ttc).
        source: String,
        /// Target font (t = 1).
        target: String,
        /// How far from source to target, from 0 to 1.
        #[arg(short, long, allow_negative_numbers = true)]
        t: f64,
        /// Output TrueType font.
        #[arg(short, long)]
        output: PathBuf,
        /// Write a JSON report: per glyph the method, fidelity, mesh repairs and warnings.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Fit accuracy of the outlines, in font units per 1000 units per em, for every glyph:
        /// smaller is closer to the morphed shape and makes a larger font (default: 0.9, and
        /// finer, down to 0.45, while a glyph keeps about as many points as its inputs).
        #[arg(long, allow_negative_numbers = true)]
        accuracy: Option<f64>,
        /// Family name of the output font (default: made from the inputs' names and t).
        #[arg(long)]
        family_name: Option<String>,
        #[command(flatten)]
        common: MorphArgs,
    },
    /// Morph two fonts at several t from one correspondence pass: one font per t, written
    /// into DIR as PREFIX-T.ttf (each the same bytes as `morph` at that t).
    Family {
        /// Source font (t = 0): PATH or PATH#N.
        source: String,
        /// Target font (t = 1).
        target: String,
        /// K fonts at t = 0, 1/(K-1), …, 1.
        #[arg(long, conflicts_with = "t", required_unless_present = "t")]
        steps: Option<usize>,
        /// The t to make, comma-separated (e.g. 0.25,0.5,0.75).
        #[arg(short, long, value_delimiter = ',', allow_negative_numbers = true)]
        t: Vec<f64>,
        /// Output folder (made if missing).
        #[arg(short, long)]
        output: PathBuf,
        /// File name prefix of the fonts.
        #[arg(long, default_value = "morph")]
        prefix: String,
        /// Write a JSON report (one for the whole family).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Fit accuracy of the outlines, in font units per 1000 units per em, for every glyph:
        /// smaller is closer to the morphed shape and makes a larger font (default: 0.9, and
        /// finer, down to 0.45, while a glyph keeps about as many points as its inputs).
        #[arg(long, allow_negative_numbers = true)]
        accuracy: Option<f64>,
        /// Family name stem; each font is named "STEM T" (default: made from the inputs' names).
        #[arg(long)]
        family_name: Option<String>,
        #[command(flatten)]
        common: MorphArgs,
    },
    /// Make one TrueType variable font with a morph axis (MRPH, 0 = SOURCE … 100 = TARGET)
    /// whose every axis value follows the as-rigid-as-possible path within the tolerance.
    Variable {
        /// Source font (axis 0): PATH or PATH#N.
        source: String,
        /// Target font (axis 100).
        target: String,
        /// Output variable TrueType font.
        #[arg(short, long)]
        output: PathBuf,
        /// At most N masters per glyph, the two ends included.
        #[arg(long, default_value_t = 16)]
        masters: usize,
        /// Largest allowed distance of a vertex from its ARAP position at any whole axis value,
        /// in font units (at most 2).
        #[arg(long, default_value_t = 1.5)]
        tolerance: f64,
        /// Write a JSON report: masters, deviation per axis value, and the morph's per-glyph report.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Family name (default: made from the inputs' names).
        #[arg(long)]
        family_name: Option<String>,
        #[command(flatten)]
        common: MorphArgs,
    },
    /// Draw characters as rows of morph frames, source to target (SVG or PNG), or write a web
    /// page with the variable font and a slider (--html DIR).
    Preview {
        /// Source font (left): PATH or PATH#N.
        source: String,
        /// Target font (right).
        target: String,
        /// The characters to show.
        #[arg(long)]
        chars: String,
        /// Frames per character, the two ends included.
        #[arg(long, default_value_t = 7)]
        frames: usize,
        /// Output sheet: NAME.svg or NAME.png.
        #[arg(short, long, required_unless_present = "html")]
        output: Option<PathBuf>,
        /// Also (or instead) write DIR/index.html and DIR/morph-VF.ttf: the variable font of the
        /// characters with a slider.
        #[arg(long)]
        html: Option<PathBuf>,
        /// Worker threads (default: one per core).
        #[arg(short, long)]
        jobs: Option<usize>,
        #[arg(short, long)]
        quiet: bool,
    },
    /// Write the chosen characters of one font as a TrueType font.
    Convert {
        /// Input font: PATH, or PATH#N for face N of a collection (.ttc).
        font: String,
        /// Output TrueType font.
        #[arg(short, long)]
        output: PathBuf,
        /// Characters to write: gb2312, gb2312-hanzi, gb2312-symbols, chars:STRING or file:PATH.
        #[arg(long, default_value = "gb2312")]
        charset: String,
        /// Family name of the output font (default: the input's).
        #[arg(long)]
        family_name: Option<String>,
        /// Units per em of the output (default: the input's). A finer grid that is a whole
        /// multiple of the input's (4000 for a 1000-unit CFF font) keeps corners exact and
        /// curves closer once control points are rounded to integers.
        #[arg(long)]
        upem: Option<u16>,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Build or inspect the stroke templates.
    Templates {
        #[command(subcommand)]
        action: TemplatesAction,
    },
    /// Print benchmark figures (see README: Benchmarks).
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// Draw how a font's glyphs are cut into the template's strokes.
    Decompose {
        /// Input font: PATH or PATH#N.
        font: String,
        /// The characters to draw.
        #[arg(long)]
        chars: String,
        /// Output SVG file.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Compare two fonts glyph by glyph: geometric IoU of their outlines (exact, no raster).
    Compare {
        /// First font (its units are the frame of comparison).
        a: String,
        /// Second font.
        b: String,
        /// Characters to compare (as for convert).
        #[arg(long, default_value = "gb2312")]
        charset: String,
        /// How many of the worst glyphs to list.
        #[arg(long, default_value_t = 10)]
        worst: usize,
    },
}

/// The options `morph`, `family` and `variable` share.
#[derive(clap::Args)]
struct MorphArgs {
    /// Characters to morph: gb2312, gb2312-hanzi, gb2312-symbols, chars:STRING or file:PATH.
    #[arg(long, default_value = "gb2312")]
    charset: String,
    /// Worker threads (default: one per core). The output does not depend on it.
    #[arg(short, long)]
    jobs: Option<usize>,
    /// Fail (exit 2, nothing written) if any glyph would be a fallback instead of a morph.
    #[arg(long)]
    strict: bool,
    /// No progress bar and no summary; errors only.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum TemplatesAction {
    /// Rebuild the templates from the hanzi-writer-data npm package (maintainers, once).
    Build {
        /// The package folder (or a folder holding node_modules/hanzi-writer-data).
        data_dir: PathBuf,
        /// Where to write the template file.
        #[arg(short, long, default_value = "templates/gb2312.zmt")]
        output: PathBuf,
    },
    /// Draw templates as an SVG sheet: strokes, key points, hidden parts, medians, triangles.
    Show {
        /// The characters to draw.
        chars: String,
        /// Output SVG file.
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Time CPD on one glyph's registration problem and dump the points (for scripts/bench-cpd.py).
    Cpd {
        /// The font.
        font: String,
        /// The character.
        #[arg(long, default_value = "永")]
        ch: char,
        /// Folder to write X.txt and Y.txt into.
        #[arg(long, default_value = "target/bench/cpd")]
        dump: PathBuf,
        #[arg(long, default_value_t = 50)]
        iterations: usize,
        #[arg(long, default_value_t = 21)]
        repeats: usize,
    },
    /// Decompose every GB2312 hanzi of a font: fidelity, warnings, per-stage times.
    Decompose {
        /// The font.
        font: String,
        /// The font is AR PL KaitiM GB (the template's own): also compare each stroke with its
        /// template stroke.
        #[arg(long)]
        truth: bool,
        /// Only the first N hanzi (for a quick look).
        #[arg(long)]
        limit: Option<usize>,
    },
    /// Morph a whole charset of a font pair: per-stage times, memory, methods, fold-overs,
    /// endpoint fidelity and size.
    Morph {
        /// Source font.
        source: String,
        /// Target font.
        target: String,
        #[arg(long, default_value = "gb2312")]
        charset: String,
        /// Worker threads (default: one per core).
        #[arg(short, long)]
        jobs: Option<usize>,
    },
    /// Synthetic styles with known strokes (mild, medium, strong): share of characters whose
    /// every stroke is found, mean stroke IoU, time per character, characters most often wrong.
    Synthetic {
        /// Only the first N hanzi.
        #[arg(long)]
        limit: Option<usize>,
        /// Instead, draw these characters' synthetic glyphs and decompositions (with -o).
        #[arg(long)]
        draw: Option<String>,
        /// Strength of the drawn styles: none (the template itself), mild, medium or strong.
        #[arg(long, default_value = "medium")]
        strength: String,
        /// Output SVG for --draw.
        #[arg(short, long, default_value = "target/bench/synthetic.svg")]
        output: PathBuf,
    },
    /// Template size, load time, union IoU against AR PL KaitiM GB; build time with --data.
    Templates {
        /// The full AR PL KaitiM GB font (gkai00mp.ttf).
        kaiti: String,
        /// hanzi-writer-data folder: also time a rebuild and measure the source curves.
        #[arg(long)]
        data: Option<PathBuf>,
    },
}

/// How a run that wrote its output ended.
#[derive(PartialEq)]
enum Outcome {
    /// Every glyph done as asked.
    Done,
    /// Written, but some glyphs are fallbacks (see the report).
    WithFallbacks,
}

fn outcome(r: &zimorph::morph::MorphReport) -> Outcome {
    if r.count(zimorph::morph::Method::Fallback) > 0 {
        Outcome::WithFallbacks
    } else {
        Outcome::Done
    }
}

fn morph_options(
    args: &MorphArgs,
    family_name: Option<String>,
    accuracy: Option<f64>,
) -> zimorph::Result<zimorph::morph::MorphOptions> {
    use std::io::IsTerminal;
    Ok(zimorph::morph::MorphOptions {
        charset: Charset::parse(&args.charset)?,
        family_name,
        jobs: args.jobs,
        progress: !args.quiet && std::io::stderr().is_terminal(),
        strict: args.strict,
        accuracy: accuracy.map_or(
            zimorph::morph::Accuracy::Inputs,
            zimorph::morph::Accuracy::Fixed,
        ),
    })
}

fn run(cli: Cli) -> zimorph::Result<Outcome> {
    match cli.command {
        Command::Morph {
            source,
            target,
            t,
            output,
            report,
            accuracy,
            family_name,
            common,
        } => {
            let quiet = common.quiet;
            let opts = morph_options(&common, family_name, accuracy)?;
            let r =
                zimorph::morph::run_morph(&source, &target, t, &output, report.as_deref(), &opts)?;
            if !quiet {
                eprintln!("wrote {}: {}", output.display(), r.summary());
            }
            return Ok(outcome(&r));
        }
        Command::Family {
            source,
            target,
            steps,
            t,
            output,
            prefix,
            report,
            accuracy,
            family_name,
            common,
        } => {
            let quiet = common.quiet;
            let ts = match steps {
                Some(k) => zimorph::morph::family_ts(k)?,
                None => t,
            };
            let opts = morph_options(&common, family_name, accuracy)?;
            let (r, paths) = zimorph::morph::run_family(
                &source,
                &target,
                &ts,
                &output,
                &prefix,
                report.as_deref(),
                &opts,
            )?;
            if !quiet {
                for p in &paths {
                    eprintln!("wrote {}", p.display());
                }
                eprintln!("{}", r.summary());
            }
            return Ok(outcome(&r));
        }
        Command::Variable {
            source,
            target,
            output,
            masters,
            tolerance,
            report,
            family_name,
            common,
        } => {
            let quiet = common.quiet;
            let opts = zimorph::variable::VariableOptions {
                morph: morph_options(&common, family_name, None)?,
                max_masters: masters,
                tolerance,
            };
            let r = zimorph::variable::run_variable(
                &source,
                &target,
                &output,
                report.as_deref(),
                &opts,
            )?;
            if !quiet {
                eprintln!("wrote {}: {}", output.display(), r.summary());
            }
            return Ok(outcome(&r.morph));
        }
        Command::Preview {
            source,
            target,
            chars,
            frames,
            output,
            html,
            jobs,
            quiet,
        } => {
            if let Some(out) = &output {
                let r = zimorph::preview::run_preview(&source, &target, &chars, frames, out, jobs)?;
                if !quiet {
                    eprintln!("wrote {}: {}", out.display(), r.summary());
                }
            }
            if let Some(dir) = &html {
                let mut opts = zimorph::variable::VariableOptions::default();
                opts.morph.jobs = jobs;
                let r = zimorph::preview::run_html(&source, &target, &chars, dir, &opts)?;
                if !quiet {
                    eprintln!(
                        "wrote {}/index.html and morph-VF.ttf: {}",
                        dir.display(),
                        r.summary()
                    );
                }
            }
        }
        Command::Convert {
            font,
            output,
            charset,
            family_name,
            upem,
            quiet,
        } => {
            let opts = zimorph::convert::ConvertOptions {
                charset: Charset::parse(&charset)?,
                family_name,
                upem,
            };
            let start = std::time::Instant::now();
            let s = zimorph::convert::run_convert(&font, &output, &opts)?;
            if !quiet {
                eprintln!(
                    "wrote {}: {} glyphs, {} not in the font, {} unreadable, {:.2} s",
                    output.display(),
                    s.written,
                    s.missing,
                    s.failed.len(),
                    start.elapsed().as_secs_f64()
                );
                for (ch, why) in s.failed.iter().take(10) {
                    eprintln!("  {ch} (U+{:04X}): {why}", *ch as u32);
                }
            }
        }
        Command::Templates {
            action: TemplatesAction::Build { data_dir, output },
        } => {
            let start = std::time::Instant::now();
            let (templates, r) = zimorph::template_build::build_all(&data_dir)?;
            let bytes = templates.encode();
            zimorph::atomic::check_output(&output, &[])?;
            zimorph::atomic::write_atomic(&output, &bytes)?;
            eprintln!(
                "wrote {}: {} templates, {} strokes ({} sampled finer to stay simple), {} connection triangles; \
                 key points per stroke mean {:.2} max {}, points per stroke mean {:.1} max {}; {} bytes; {:.1} s",
                output.display(), r.characters, r.strokes, r.refined_strokes, r.connections,
                r.key_points_mean, r.key_points_max, r.points_mean, r.points_max, bytes.len(),
                start.elapsed().as_secs_f64()
            );
        }
        Command::Templates {
            action: TemplatesAction::Show { chars, output },
        } => {
            let templates = zimorph::template::Templates::embedded()?;
            let svg = zimorph::draw::template_sheet(templates, &chars)?;
            zimorph::atomic::check_output(&output, &[])?;
            zimorph::atomic::write_atomic(&output, svg.as_bytes())?;
        }
        Command::Bench {
            what:
                BenchWhat::Cpd {
                    font,
                    ch,
                    dump,
                    iterations,
                    repeats,
                },
        } => {
            print!(
                "{}",
                zimorph::bench::cpd(&font, ch, &dump, iterations, repeats)?
            );
        }
        Command::Bench {
            what: BenchWhat::Decompose { font, truth, limit },
        } => {
            print!("{}", zimorph::bench::decompose(&font, truth, limit)?);
        }
        Command::Bench {
            what:
                BenchWhat::Morph {
                    source,
                    target,
                    charset,
                    jobs,
                },
        } => {
            let charset = Charset::parse(&charset)?;
            print!(
                "{}",
                zimorph::bench::morph(&source, &target, &charset, jobs)?
            );
        }
        Command::Bench {
            what:
                BenchWhat::Synthetic {
                    limit,
                    draw,
                    strength,
                    output,
                },
        } => match draw {
            None => print!("{}", zimorph::bench::synthetic(limit)?),
            Some(chars) => print!(
                "{}",
                zimorph::bench::synthetic_drawing(&chars, &strength, &output)?
            ),
        },
        Command::Bench {
            what: BenchWhat::Templates { kaiti, data },
        } => {
            print!("{}", zimorph::bench::templates(&kaiti, data.as_deref())?);
        }
        Command::Decompose {
            font,
            chars,
            output,
        } => {
            let file = zimorph::input::FontFile::open(&font)?;
            zimorph::atomic::check_output(&output, &[&file.spec.path])?;
            let f = zimorph::input::Font::parse(&file)?;
            let placement = zimorph::placement::Placement::estimate(&f);
            let templates = zimorph::template::Templates::embedded()?;
            let list: Vec<char> = chars.chars().filter(|c| !c.is_whitespace()).collect();
            let results = zimorph::decompose::decompose_chars(
                &f,
                &placement,
                templates,
                &list,
                &Default::default(),
            );
            for r in &results {
                match &r.result {
                    Ok(d) => eprintln!(
                        "{}: {} strokes, IoU {:.4}, {} warning(s)",
                        r.ch,
                        d.strokes.len(),
                        d.iou,
                        d.warnings.len()
                    ),
                    Err(e) => eprintln!("{}: not decomposed: {e}", r.ch),
                }
            }
            zimorph::atomic::write_atomic(
                &output,
                zimorph::draw::decomposition_sheet(&results, &[]).as_bytes(),
            )?;
        }
        Command::Compare {
            a,
            b,
            charset,
            worst,
        } => {
            use zimorph::charset::Class;
            use zimorph::input::{Font, FontFile};
            let charset = Charset::parse(&charset)?;
            let (fa, fb) = (FontFile::open(&a)?, FontFile::open(&b)?);
            let (fa, fb) = (Font::parse(&fa)?, Font::parse(&fb)?);
            let c = zimorph::compare::compare_fonts(&fa, &fb, &charset);
            println!(
                "{} glyphs compared, {} in only one font or unreadable",
                c.glyphs.len(),
                c.unmatched
            );
            for (label, class) in [
                ("all", None),
                ("hanzi", Some(Class::Hanzi)),
                ("symbols", Some(Class::Symbol)),
            ] {
                let n = c
                    .glyphs
                    .iter()
                    .filter(|g| class.is_none_or(|k| g.class == k))
                    .count();
                if n > 0 {
                    println!(
                        "{label:8} n={n:5}  IoU mean {:.4}  p5 {:.4}  min {:.4}",
                        c.mean(class),
                        c.percentile(class, 5.0),
                        c.percentile(class, 0.0)
                    );
                }
            }
            let list: Vec<String> = c
                .worst(worst)
                .iter()
                .map(|g| format!("{} {:.4}", g.ch, g.iou))
                .collect();
            println!("worst: {}", list.join(", "));
        }
    }
    Ok(Outcome::Done)
}

/// Exit codes: 0 done; 3 written, with fallback glyphs (listed in the report); 2 failed,
/// nothing written (clap's usage errors are 2 as well).
fn main() -> ExitCode {
    keep_freed_memory();
    match run(Cli::parse()) {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::WithFallbacks) => ExitCode::from(3),
        Err(e) => {
            eprintln!("zimorph: error: {e}");
            ExitCode::from(2)
        }
    }
}
