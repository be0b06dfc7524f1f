// mcapcheck reads an MCAP file with the official Go mcap library (the one the
// mcap CLI is built on) and fails on anything that library rejects: bad
// magic, bad records, chunk CRC mismatches, a missing or inconsistent
// summary, messages on unknown channels, schemas with the wrong encoding.
//
//	go run ./tools/mcapcheck FILE.mcap...
package main

import (
	"errors"
	"fmt"
	"io"
	"os"

	"github.com/foxglove/mcap/go/mcap"
)

func check(path string) error {
	f, err := os.Open(path)
	if err != nil {
		return err
	}
	defer f.Close()

	// 1. Linear pass with CRC validation over every record.
	lexer, err := mcap.NewLexer(f, &mcap.LexerOptions{ValidateChunkCRCs: true, EmitChunks: false})
	if err != nil {
		return fmt.Errorf("lexer: %w", err)
	}
	channels := map[uint16]bool{}
	schemas := map[uint16]string{}
	var linearMessages uint64
	buf := make([]byte, 1024)
	sawFooter := false
	for {
		tok, data, err := lexer.Next(buf)
		if errors.Is(err, io.EOF) {
			break
		}
		if err != nil {
			return fmt.Errorf("record: %w", err)
		}
		if len(data) > len(buf) {
			buf = data
		}
		switch tok {
		case mcap.TokenSchema:
			s, err := mcap.ParseSchema(data)
			if err != nil {
				return err
			}
			schemas[s.ID] = s.Encoding
		case mcap.TokenChannel:
			c, err := mcap.ParseChannel(data)
			if err != nil {
				return err
			}
			if _, ok := schemas[c.SchemaID]; !ok {
				return fmt.Errorf("channel %s refers to unknown schema %d", c.Topic, c.SchemaID)
			}
			channels[c.ID] = true
		case mcap.TokenMessage:
			m, err := mcap.ParseMessage(data)
			if err != nil {
				return err
			}
			if !channels[m.ChannelID] {
				return fmt.Errorf("message on unknown channel %d", m.ChannelID)
			}
			linearMessages++
		case mcap.TokenFooter:
			sawFooter = true
		}
	}
	if !sawFooter {
		return fmt.Errorf("no footer: the file was not finished")
	}
	// 2. Indexed read through the summary.
	if _, err := f.Seek(0, io.SeekStart); err != nil {
		return err
	}
	reader, err := mcap.NewReader(f)
	if err != nil {
		return fmt.Errorf("reader: %w", err)
	}
	info, err := reader.Info()
	if err != nil {
		return fmt.Errorf("summary: %w", err)
	}
	if info.Statistics == nil || info.Statistics.MessageCount != linearMessages {
		return fmt.Errorf("statistics disagree with the records (%d messages read)", linearMessages)
	}
	it, err := reader.Messages(mcap.UsingIndex(true))
	if err != nil {
		return fmt.Errorf("index: %w", err)
	}
	var indexed uint64
	for {
		_, _, _, err := it.NextInto(nil)
		if errors.Is(err, io.EOF) {
			break
		}
		if err != nil {
			return fmt.Errorf("indexed read: %w", err)
		}
		indexed++
	}
	if indexed != linearMessages {
		return fmt.Errorf("index gives %d messages, records %d", indexed, linearMessages)
	}
	for id, enc := range schemas {
		if enc != "jsonschema" {
			return fmt.Errorf("schema %d has encoding %q", id, enc)
		}
	}
	fmt.Printf("%s: ok: %d messages, %d channels, %d chunks, %d metadata\n",
		path, linearMessages, len(channels), len(info.ChunkIndexes), len(info.MetadataIndexes))
	return nil
}

func main() {
	if len(os.Args) < 2 {
		fmt.Fprintln(os.Stderr, "usage: mcapcheck FILE.mcap...")
		os.Exit(2)
	}
	failed := false
	for _, p := range os.Args[1:] {
		if err := check(p); err != nil {
			fmt.Fprintf(os.Stderr, "%s: %v\n", p, err)
			failed = true
		}
	}
	if failed {
		os.Exit(1)
	}
}
