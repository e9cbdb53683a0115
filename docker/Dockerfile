# coaxsim container image: build with the Rust toolchain, run from a slim image holding only the
# binary and the default parameters. Build from the repository root:
#   docker build -f docker/Dockerfile -t coaxsim .
FROM rust:1-slim-bookworm AS build
WORKDIR /src
# Manifest first so dependency builds are cached between source changes.
COPY Cargo.toml Cargo.lock ./
COPY benches benches
COPY assets assets
COPY params params
COPY src src
RUN cargo build --release --locked --bin coaxsim

FROM debian:bookworm-slim
COPY --from=build /src/target/release/coaxsim /usr/local/bin/coaxsim
COPY params /opt/coaxsim/params
WORKDIR /work
# 5760/tcp: MAVLink TCP server; 14550/udp: MAVLink UDP (use --endpoint udpin:0.0.0.0:14550 to
# receive on it); 9002/udp: ArduPilot SITL physics (--sitl ardupilot).
EXPOSE 5760/tcp 14550/udp 9002/udp
ENTRYPOINT ["coaxsim"]
CMD ["run"]
