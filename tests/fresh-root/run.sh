#!/usr/bin/env bash
# The README's two commands on a machine that has only a Rust toolchain and a C/C++ compiler:
# a fresh Debian root (debootstrap minbase + build-essential, curl, git; no Mesa or any
# graphics driver, no ffmpeg or libav*, no pkg-config, no Python), rustup's minimal toolchain
# installed inside as a new user would, and a clean clone of this repository's HEAD. Prints
# the wall time of each command. Needs root, and about 6 GB in WORKDIR.
#
#   tests/fresh-root/run.sh [WORKDIR]        (default /var/tmp/acego-fresh-root)
set -euo pipefail

repo="$(git -C "$(dirname "$0")" rev-parse --show-toplevel)"
work="${1:-/var/tmp/acego-fresh-root}"
root="$work/root"
suite="${SUITE:-bookworm}"
mirror="${MIRROR:-http://deb.debian.org/debian}"
toolchain="$(sed -n 's/^rust-version = "\(.*\)"/\1/p' "$repo/Cargo.toml")"

command -v debootstrap >/dev/null || { apt-get update -qq && apt-get install -y -qq debootstrap; }
if [ ! -x "$root/usr/bin/g++" ]; then
  rm -rf "$root"
  mkdir -p "$root"
  debootstrap --variant=minbase --include=build-essential,ca-certificates,curl,git "$suite" "$root" "$mirror"
fi

cleanup() { for m in dev/pts dev proc sys; do umount "$root/$m" 2>/dev/null || true; done; }
trap cleanup EXIT
mount -t proc proc "$root/proc"
mount -t sysfs sys "$root/sys"
mount --bind /dev "$root/dev"
mount --bind /dev/pts "$root/dev/pts"
cp /etc/resolv.conf "$root/etc/resolv.conf"
# The host's extra CA certificates (a TLS-inspecting proxy), if any: network setup, not ours.
if ls /usr/local/share/ca-certificates/*.crt >/dev/null 2>&1; then
  mkdir -p "$root/usr/local/share/ca-certificates"
  cp /usr/local/share/ca-certificates/*.crt "$root/usr/local/share/ca-certificates/"
  chroot "$root" update-ca-certificates >/dev/null
fi

# An ordinary user, as on a laptop (rustup refuses a HOME that is not the user's own).
chroot "$root" id -u user >/dev/null 2>&1 || chroot "$root" useradd -m -s /bin/bash user
rm -rf "$root/home/user"
mkdir -p "$root/home/user"
git clone -q "$repo" "$root/home/user/acego-view"
chroot "$root" chown -R user:user /home/user

chroot --userspec=user:user "$root" /usr/bin/env -i HOME=/home/user PATH=/usr/local/bin:/usr/bin:/bin TERM=dumb \
  /bin/bash -euo pipefail -c "
cd /home/user
curl -sSf https://static.rust-lang.org/rustup/dist/x86_64-unknown-linux-gnu/rustup-init -o rustup-init
chmod +x rustup-init
./rustup-init -y -q --profile minimal --default-toolchain '$toolchain' >/dev/null
. /home/user/.cargo/env
echo \"toolchain: \$(rustc --version); compiler: \$(gcc --version | head -1)\"
for what in 'Mesa (lavapipe)' ffmpeg libavcodec pkg-config python3; do
  case \$what in
    'Mesa (lavapipe)') ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1 && echo \"unexpected: \$what\" && exit 1 ;;
    libavcodec) ls /usr/lib/*/libavcodec* >/dev/null 2>&1 && echo \"unexpected: \$what\" && exit 1 ;;
    *) command -v \$what >/dev/null && echo \"unexpected: \$what\" && exit 1 ;;
  esac
done
echo 'absent: Mesa, ffmpeg, libav*, pkg-config, python3'
cd acego-view
start=\$(date +%s)
cargo run -q --release -p acego-view -- --headless report --out report
test -s report/index.html && test -s report/coverage.png && ls report/episodes/*_sheet.png >/dev/null
echo \"README command 1 (report on the demo, cold build included): \$(( \$(date +%s) - start )) s\"
start=\$(date +%s)
status=0
cargo test -q --workspace >test.log 2>&1 || status=\$?
echo \"test binaries passing: \$(grep -c '^test result: ok' test.log)\"
[ \$status -eq 0 ] || { grep -E 'FAILED|panicked|error' test.log | head -40; exit 1; }
echo \"README command 2 (cargo test --workspace, debug build included): \$(( \$(date +%s) - start )) s\"
"
