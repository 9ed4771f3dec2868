#!/usr/bin/env bash
# check_package.sh BUILD_DIR SOURCE_DIR VERSION CPACK: the Debian package end to end.
#
#  1. builds the .deb as `make package` does (cpack, into a scratch folder);
#  2. checks its control fields (Depends computed, and naming every library the programs link),
#     its conffiles and maintainer scripts, and that `dpkg -c` lists exactly the expected files;
#  3. installs it with `apt-get install ./walkerd_*.deb` into a scratch root: a copy-on-write
#     overlay of this very system in a private mount namespace, so apt resolves Depends against
#     what is really installed and the maintainer scripts run with the real adduser, systemctl
#     and systemd-sysusers — and the host is never changed (the overlay's upper layer is a tmpfs
#     that vanishes with the namespace);
#  4. checks the installed tree: the programs run, the user and group exist, the conffiles and
#     the fall model are where the configuration expects them, the metrics folder tmpfiles.d
#     made is linked from node_exporter's textfile directory, the unit verifies clean and its
#     exposure is <= 2.0 (check_unit.sh); then purges it;
#  5. repeats the install where systemd-sysusers is missing (postinst falls back to adduser) and
#     /run/systemd/system exists without a systemd answering (daemon-reload fails: no harm).
# Exit 77 (skipped) when a tool it needs is missing or it may not mount, saying which.
set -euo pipefail
build=$(cd "${1:?usage: check_package.sh BUILD_DIR SOURCE_DIR VERSION CPACK}" && pwd)
src=$(cd "${2:?}" && pwd)
version=${3:?}
cpack=${4:?}
here=$(cd "$(dirname "$0")" && pwd)
work=$build/pkg_check

skip() {
  echo "SKIPPED: $*"
  exit 77
}
fail() {
  echo "check_package: FAIL: $*" >&2
  exit 1
}
step() { echo "check_package: [${SECONDS}s] $*"; }

# --- inside the private mount namespace (the script calls itself through unshare) ------------
if [[ ${WALKER_PKG_NAMESPACE:-} == 1 ]]; then
  deb=$5
  root=$work/root
  layer=$work/layer

  mount_root() {
    mkdir -p "$root" "$layer"
    mount -t tmpfs -o mode=0755 walker-pkg "$layer"
    mkdir "$layer/upper" "$layer/work"
    mount -t overlay walker-pkg -o "lowerdir=/,upperdir=$layer/upper,workdir=$layer/work" "$root"
    mount -t proc proc "$root/proc"
    mount --rbind /dev "$root/dev"
    # A fresh /run: nothing of the host's runtime state (no systemd there, as in a chroot).
    mount -t tmpfs -o mode=0755 walker-run "$root/run"
    mount -t tmpfs -o mode=1777 walker-tmp "$root/tmp"
    # Everything below writes under $root: only ever into the overlay, never into the host.
    { mountpoint -q "$root" && mountpoint -q "$root/tmp"; } || fail "the scratch root is not mounted"
    cp "$deb" "$root/tmp/"
    # A host that has walkerd already (a walker, a developer who installed it): start the scratch
    # root from a system without it, as the package's first installation.
    if in_root dpkg-query -W walkerd >/dev/null 2>&1; then
      in_root dpkg --purge walkerd >/dev/null
      step "scratch root: the host's walkerd package purged first"
    fi
    if in_root getent passwd walkerd >/dev/null; then in_root userdel walkerd; fi
    if in_root getent group walkerd >/dev/null; then in_root groupdel walkerd; fi
  }
  unmount_root() {
    umount -R "$root"
    umount "$layer"
  }
  in_root() {
    chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin LC_ALL=C.UTF-8 \
      DEBIAN_FRONTEND=noninteractive "$@"
  }
  # walkerd:walkerd, a system account (uid and gid below 1000) without a login.
  check_user() {
    local user group uid gid home shell
    user=$(in_root getent passwd walkerd) || fail "postinst created no user walkerd"
    group=$(in_root getent group walkerd) || fail "postinst created no group walkerd"
    IFS=: read -r _ _ uid gid _ home shell <<<"$user"
    [[ $uid -lt 1000 && $home == /var/lib/walkerd && $shell == /usr/sbin/nologin ]] ||
      fail "user walkerd is not the system user of walkerd.sysusers: $user"
    [[ $gid == "$(cut -d: -f3 <<<"$group")" ]] || fail "walkerd's primary group is not walkerd"
    step "user: $user; group: $group"
  }
  # The programs and data, as the installed system sees them.
  check_installed() {
    local got
    # shellcheck disable=SC2016 # dpkg-query's own ${field} syntax
    got=$(in_root dpkg-query -W -f='${Status} ${Version}' walkerd)
    [[ $got == "install ok installed $version-1" ]] || fail "dpkg-query: '$got'"
    got=$(in_root /usr/bin/walkerd --version)
    [[ $got == "walkerd $version" ]] || fail "installed walkerd --version printed '$got'"
    in_root walkerctl --help >/dev/null || fail "installed walkerctl --help failed"
    in_root walkersim --help >/dev/null || fail "installed walkersim --help failed"
    step "installed walkerd --version: $got; walkerctl and walkersim run"
    check_user

    local conffiles
    # shellcheck disable=SC2016
    conffiles=$(in_root dpkg-query -W -f='${Conffiles}' walkerd | awk 'NF { print $1 }' | sort |
      tr '\n' ' ')
    [[ $conffiles == "/etc/walkerd/fall_model.bin /etc/walkerd/walkerd.toml " ]] ||
      fail "dpkg knows these conffiles: '$conffiles'"
    # The model is where the configuration says: fall.model_file, relative to the file's folder.
    local model
    model=$(/usr/bin/python3 -c 'import sys, tomllib, os.path
c = tomllib.load(open(sys.argv[1], "rb"))
print(os.path.join("/etc/walkerd", c["fall"]["model_file"]))' "$root/etc/walkerd/walkerd.toml")
    cmp "$root$model" "$src/config/fall_model.bin" || fail "$model: not the project's model"
    # ... and the installed walkerctl reads the installed model and the installed configuration.
    mkdir -p "$root/tmp/no-trials"
    got=$(in_root walkerctl eval-fall --data /tmp/no-trials --model "$model" 2>&1 || true)
    [[ $got == *"no SisFall trials under /tmp/no-trials"* ]] ||
      fail "walkerctl eval-fall could not read $model: $got"
    in_root walkerctl scenario ellipse --config /etc/walkerd/walkerd.toml --seconds 0.2 \
      >/dev/null || fail "the installed /etc/walkerd/walkerd.toml is refused"
    # The datagrams are authenticated out of the box: postinst made the key the configuration
    # names, walkerd's alone, and the installed configuration checks clean with it.
    got=$(in_root stat -c '%a %U:%G' /etc/walkerd/udp.key) || fail "postinst made no udp.key"
    [[ $got == "600 walkerd:walkerd" ]] || fail "/etc/walkerd/udp.key is $got, not 600 walkerd:walkerd"
    in_root walkerctl config check /etc/walkerd/walkerd.toml >/dev/null ||
      fail "walkerctl config check /etc/walkerd/walkerd.toml refuses the installed files"
    step "/etc/walkerd/udp.key: $got; the installed configuration checks valid"
    for f in lib/systemd/system/walkerd.service etc/walkerd/walkerd.toml \
      usr/share/walkerd/walker.dbc; do
      [[ -f $root/$f ]] || fail "/$f: not installed"
    done
    cmp "$root/etc/walkerd/walkerd.toml" "$src/config/walkerd.toml"
    cmp "$root/lib/systemd/system/walkerd.service" "$src/systemd/walkerd.service"
    cmp "$root/usr/lib/sysusers.d/walkerd.conf" "$src/systemd/walkerd.sysusers"
    step "conffiles $conffiles; fall.model_file -> $model, loaded by the installed walkerctl"

    # Prometheus (docs/metrics.md): postinst made the textfile folder from tmpfiles.d, walkerd's
    # and readable by node_exporter (user prometheus), with an empty file in it, which the link
    # in node_exporter's default textfile directory reaches; the unit may write the folder.
    got=$(in_root stat -c '%a %U:%G' /run/walkerd-metrics) || fail "postinst made no /run/walkerd-metrics"
    [[ $got == "755 walkerd:walkerd" ]] || fail "/run/walkerd-metrics is $got, not 755 walkerd:walkerd"
    got=$(in_root stat -L -c '%a %U:%G %s' /var/lib/prometheus/node-exporter/walkerd.prom) ||
      fail "the link in node_exporter's textfile directory reaches no file"
    [[ $got == "644 walkerd:walkerd 0" ]] || fail "the textfile the link reaches is '$got'"
    grep -qx 'ReadWritePaths=-/run/walkerd-metrics' "$root/lib/systemd/system/walkerd.service" ||
      fail "the unit does not let walkerd write /run/walkerd-metrics"
    cmp "$root/usr/share/walkerd/prometheus/walkerd.rules.yml" \
      "$src/config/prometheus/walkerd.rules.yml"
    cmp "$root/usr/lib/tmpfiles.d/walkerd.conf" "$src/systemd/walkerd.tmpfiles"
    # The installed walkerd, as user walkerd with the installed configuration, writes its metrics
    # there, and another user (nobody, as node_exporter's prometheus) reads them through the link.
    in_root setpriv --reuid=walkerd --regid=walkerd --init-groups /usr/bin/walkerd \
      --config /etc/walkerd/walkerd.toml --sim --fast --duration 1 --control-socket "" \
      >"$work/metrics-run.log" 2>&1 || { cat "$work/metrics-run.log"; fail "walkerd --sim as walkerd failed"; }
    got=$(in_root setpriv --reuid=65534 --regid=65534 --clear-groups \
      cat /var/lib/prometheus/node-exporter/walkerd.prom) || fail "nobody cannot read the metrics"
    grep -qx 'walkerd_running 0' <<<"$got" && grep -qx 'walkerd_mode{mode="idle"} 1' <<<"$got" ||
      fail "the installed walkerd's last metrics file is not what it wrote: $got"
    step "/run/walkerd-metrics: 755 walkerd:walkerd, written by the installed walkerd as walkerd," \
      "read by nobody through node_exporter's textfile directory ($(wc -l <<<"$got") lines)"

    "$here/check_unit.sh" "$root"
  }
  check_purge() {
    in_root apt-get purge -y -q walkerd >"$work/purge.log" 2>&1 ||
      { cat "$work/purge.log"; fail "apt-get purge walkerd failed"; }
    for f in usr/bin/walkerd lib/systemd/system/walkerd.service etc/walkerd/walkerd.toml \
      etc/walkerd/fall_model.bin etc/walkerd/udp.key run/walkerd-metrics \
      var/lib/prometheus/node-exporter/walkerd.prom usr/share/walkerd/prometheus; do
      [[ ! -e $root/$f ]] || fail "/$f is still there after purge"
    done
    in_root getent passwd walkerd >/dev/null || fail "purge removed the user (it must stay)"
    step "purged: files gone, user walkerd kept"
  }
  install_deb() {
    in_root apt-get install -y -q --no-install-recommends "/tmp/${deb##*/}" \
      >"$work/$1.log" 2>&1 || { cat "$work/$1.log"; fail "apt-get install ./${deb##*/} failed"; }
    grep -q "Setting up walkerd ($version-1)" "$work/$1.log" ||
      { cat "$work/$1.log"; fail "apt did not set up walkerd $version-1"; }
  }

  mount_root
  install_deb install
  # Without systemd the maintainer scripts have nothing to complain about.
  ! grep -E '^(W|E): |[Ff]ailed|[Ee]rror|[Ww]arning' "$work/install.log" ||
    fail "apt-get install printed warnings or errors (above)"
  step "apt-get install ./${deb##*/} into the scratch root: ok"
  check_installed
  check_purge
  unmount_root

  # Without systemd-sysusers (a system without systemd), and with a /run/systemd/system whose
  # manager does not answer: adduser makes the same user, and the failing daemon-reload is no
  # reason to fail the installation.
  mount_root
  rm -f "$root/usr/bin/systemd-sysusers"
  ! in_root sh -c 'command -v systemd-sysusers' >/dev/null || fail "systemd-sysusers still there"
  mkdir -p "$root/run/systemd/system"
  install_deb install-adduser
  step "apt-get install without systemd-sysusers, systemd not answering: ok"
  check_user
  check_purge
  unmount_root
  exit 0
fi

# --- on the host ------------------------------------------------------------------------------
declare -A package_of=([dpkg]=dpkg [dpkg-deb]=dpkg [dpkg-shlibdeps]=dpkg-dev [apt-get]=apt
  [systemd-analyze]=systemd [unshare]=util-linux [chroot]=coreutils [readelf]=binutils)
for tool in "${!package_of[@]}"; do
  command -v "$tool" >/dev/null ||
    skip "$tool not installed (Debian package ${package_of[$tool]}; tools/install-deps.sh)"
done
[[ -x $cpack ]] || skip "$cpack: not found"
[[ -x /usr/bin/python3 ]] || skip "/usr/bin/python3 not installed"
[[ $(id -u) -eq 0 ]] || skip "needs root: dpkg installs as root, the scratch root is an overlay mount"
unshare --mount --propagation private true 2>/dev/null ||
  skip "cannot create a private mount namespace (unshare --mount: needs CAP_SYS_ADMIN)"
grep -qw overlay /proc/filesystems || skip "this kernel has no overlay file system"

rm -rf "$work"
mkdir -p "$work"

# 1. The package, as `make package` builds it.
"$cpack" --config "$build/CPackConfig.cmake" -B "$work/out" >"$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log"; fail "cpack failed"; }
arch=$(dpkg --print-architecture)
deb=$work/out/walkerd_${version}-1_${arch}.deb
[[ -f $deb ]] || fail "cpack made no $deb: $(ls "$work/out")"
step "built ${deb##*/} ($(stat -c %s "$deb") bytes)"

# 2. Control fields.
field() { dpkg-deb -f "$deb" "$1"; }
[[ $(field Package) == walkerd ]] || fail "Package: $(field Package)"
[[ $(field Version) == "$version-1" ]] || fail "Version: $(field Version), project $version"
[[ $(field Architecture) == "$arch" ]] || fail "Architecture: $(field Architecture)"
[[ -n $(field Maintainer) && -n $(field Description) ]] || fail "no Maintainer or Description"
depends=$(field Depends)
step "Depends: $depends"
# Computed by dpkg-shlibdeps: the versioned libc6 comes only from there; adduser is postinst's.
[[ $depends == *"libc6 (>= "* && $depends == *adduser* ]] ||
  fail "Depends was not computed from the binaries"
# Every library a program links directly belongs to a package named in Depends.
depends_names=$(tr ',' '\n' <<<"$depends" | awk '{ print $1 }')
dpkg-deb -x "$deb" "$work/tree"
declare -A library_of # soname -> its path as the loader finds it
for program in walkerd walkerctl walkersim; do
  binary=$work/tree/usr/bin/$program
  loader=$(ldd "$binary")
  while read -r soname; do
    path=$(awk -v s="$soname" '$1 == s { print $3 }' <<<"$loader")
    [[ -n $path ]] || fail "$program: $soname not found by ldd"
    library_of[$soname]=$path
  done < <(readelf -d "$binary" | sed -n 's/^.*(NEEDED).*\[\(.*\)\]$/\1/p')
done
# dpkg may know a library by /lib or /usr/lib (usrmerge), and by its link or its file: ask for
# all forms in one call (each call reads the whole database).
candidates() { printf '%s\n' "$1" "$(realpath "$1")" "${1#/usr}" "/usr$1"; }
owners=$(for path in "${library_of[@]}"; do candidates "$path"; done | sort -u |
  xargs dpkg -S 2>/dev/null || true)
for soname in "${!library_of[@]}"; do
  package=
  while read -r candidate; do
    package=$(awk -v p="$candidate" '{ f = $NF } f == p { sub(/:.*/, "", $1); print $1; exit }' \
      <<<"$owners")
    [[ -z $package ]] || break
  done < <(candidates "${library_of[$soname]}")
  [[ -n $package ]] || fail "no package owns ${library_of[$soname]} ($soname)"
  # Depends may name the package itself or a virtual package it provides (dpkg-shlibdeps writes
  # spdlog as libspdlog1.10-fmt9, which libspdlog1.10 provides).
  provides=$(dpkg-query -W -f='${Provides}' "$package" 2>/dev/null | tr ',' '\n' |
    sed 's/(.*//; s/ //g')
  { grep -qx -- "$package" <<<"$depends_names" ||
    { [[ -n $provides ]] && grep -qxF -f <(printf '%s\n' "$provides") <<<"$depends_names"; }; } ||
    fail "$soname comes from package $package, which Depends does not name"
done
step "every library the programs link is in Depends"

# Control archive: conffiles exactly the two files in /etc, maintainer scripts executable.
dpkg-deb -e "$deb" "$work/control"
[[ $(cat "$work/control/conffiles") == $'/etc/walkerd/walkerd.toml\n/etc/walkerd/fall_model.bin' ]] ||
  fail "conffiles: $(cat "$work/control/conffiles")"
for script in postinst prerm postrm; do
  [[ -x $work/control/$script ]] || fail "maintainer script $script missing or not executable"
done

# Exactly the expected files, with their modes and owner (dpkg -c is dpkg-deb -c).
{
  for d in etc etc/walkerd lib lib/systemd lib/systemd/system usr usr/bin usr/lib \
    usr/lib/sysusers.d usr/lib/tmpfiles.d usr/share usr/share/doc usr/share/doc/walkerd \
    usr/share/walkerd usr/share/walkerd/prometheus var var/lib var/lib/prometheus \
    var/lib/prometheus/node-exporter; do
    echo "drwxr-xr-x root/root ./$d/"
  done
  echo "lrwxrwxrwx root/root ./var/lib/prometheus/node-exporter/walkerd.prom"
  for f in usr/bin/walkerctl usr/bin/walkerd usr/bin/walkersim; do
    echo "-rwxr-xr-x root/root ./$f"
  done
  for f in etc/walkerd/walkerd.toml etc/walkerd/fall_model.bin \
    lib/systemd/system/walkerd.service usr/lib/sysusers.d/walkerd.conf \
    usr/lib/tmpfiles.d/walkerd.conf usr/share/walkerd/prometheus/walkerd.rules.yml \
    usr/share/walkerd/walker.dbc usr/share/doc/walkerd/README.md; do
    echo "-rw-r--r-- root/root ./$f"
  done
  for f in "$src"/docs/*.md; do
    echo "-rw-r--r-- root/root ./usr/share/doc/walkerd/${f##*/}"
  done
} | sort -k3 >"$work/expected.list"
dpkg-deb -c "$deb" | awk '{ print $1, $2, $6 }' | sort -k3 >"$work/actual.list"
diff -u "$work/expected.list" "$work/actual.list" ||
  fail "dpkg -c does not list exactly the expected files (- expected, + in the package)"
step "dpkg -c: exactly the $(wc -l <"$work/expected.list") expected entries"
cmp "$work/tree/etc/walkerd/fall_model.bin" "$src/config/fall_model.bin"
cmp "$work/tree/etc/walkerd/walkerd.toml" "$src/config/walkerd.toml"
link=$(readlink "$work/tree/var/lib/prometheus/node-exporter/walkerd.prom")
[[ $link == /run/walkerd-metrics/walkerd.prom ]] || fail "node_exporter's walkerd.prom links to '$link'"

# 3-5. Install, check, purge, in the scratch root.
WALKER_PKG_NAMESPACE=1 unshare --mount --propagation private \
  "$0" "$build" "$src" "$version" "$cpack" "$deb"
step "ok"
