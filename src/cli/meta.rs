//! Commands about strider itself, made from its definitions: `strider schema` (the scene
//! format's XSD), `strider completions SHELL` and `strider man [-o DIR]` (from the clap
//! definition of the command line).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::CommandFactory;

use super::Cli;

/// `strider schema`.
#[derive(Debug, clap::Args)]
pub struct SchemaArgs {
    /// Write the XSD to FILE (atomically) instead of printing it.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// `strider completions`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Install, for example:
  bash:  strider completions bash > ~/.local/share/bash-completion/completions/strider
  zsh:   strider completions zsh > ~/.zfunc/_strider   (with ~/.zfunc on $fpath)
  fish:  strider completions fish > ~/.config/fish/completions/strider.fish")]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `strider man`.
#[derive(Debug, clap::Args)]
pub struct ManArgs {
    /// Write `strider.1` and one `strider-COMMAND.1` per subcommand into DIR (created if
    /// missing) instead of printing `strider.1`.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: Option<PathBuf>,
}

/// Prints or writes the scene format's XSD.
pub fn schema(args: &SchemaArgs) -> anyhow::Result<()> {
    match &args.output {
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(strider::scene::SCHEMA.as_bytes())?;
            out.flush()?;
        }
        Some(path) => {
            write_file(path, strider::scene::SCHEMA.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// Prints the completion script for a shell.
pub fn completions(args: &CompletionsArgs) -> anyhow::Result<()> {
    let mut cmd = Cli::command();
    let mut out = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "strider", &mut out);
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(&out)?;
    stdout.flush()?;
    Ok(())
}

/// The man page of `cmd` (roff), titled `title`.
fn man_page(cmd: clap::Command, title: &str) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::new();
    clap_mangen::Man::new(cmd).title(title).render(&mut out)?;
    Ok(out)
}

/// Prints `strider.1`, or writes it and the subcommands' pages into a directory.
pub fn man(args: &ManArgs) -> anyhow::Result<()> {
    let mut cmd = Cli::command();
    cmd.build();
    let Some(dir) = &args.output else {
        let page = man_page(cmd, "strider")?;
        let mut stdout = std::io::stdout().lock();
        stdout.write_all(&page)?;
        stdout.flush()?;
        return Ok(());
    };
    // Every page first: nothing is written unless all of them render.
    let mut pages = vec![("strider.1".to_string(), man_page(cmd.clone(), "strider")?)];
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        let name = format!("strider-{}", sub.get_name());
        let sub = sub
            .clone()
            .bin_name(format!("strider {}", sub.get_name()))
            .version(env!("CARGO_PKG_VERSION"));
        pages.push((format!("{name}.1"), man_page(sub, &name)?));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, page) in &pages {
        write_file(&dir.join(name), page)?;
    }
    eprintln!("wrote {} man pages to {}", pages.len(), dir.display());
    Ok(())
}

/// Writes `bytes` to `path` through a temporary beside it, renamed when complete.
fn write_file(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    strider::encode::atomic::write_atomically(path, |out| {
        out.write_all(bytes).map_err(anyhow::Error::from)
    })
    .with_context(|| format!("writing {}", path.display()))
}
